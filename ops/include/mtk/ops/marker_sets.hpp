#pragma once
// Optical markers to a skeleton: joint centres from a documented marker set, then the
// positions solve (<mtk/ops/positions_solve.hpp>). One set is known, in its two common
// spellings: Vicon's Plug-in Gait full body (LASI RASI LPSI RPSI, or SACR; LKNE LANK LTOE;
// LSHO LELB LWRA LWRB LFIN; C7 T10 CLAV STRN; LFHD RFHD LBHD RBHD), and CMU's 41-marker
// set, which names the pelvis markers LFWT RFWT LBWT RBWT. Labels may carry a subject
// prefix ("Justin:LASI"). The joint centres, in the file's unit, frame by frame:
//
// - pelvis frame: origin the mid-point of the front pelvis markers (ASIS), y toward the
//   left ASIS, x forward (from the back markers' mid-point, made normal to y), z = x cross y;
// - hips: Harrington et al. 2007 (J Biomech 40:595), with PW the ASIS distance and PD the
//   front-to-back mid-point distance (medians over the trial): forward -0.24 PD - 9.9 mm,
//   up -0.30 PW - 10.9 mm, out to the side 0.33 PW + 7.3 mm;
// - knees and ankles: the lateral marker moved toward the body's middle (the pelvis' y
//   axis made normal to the bone) by the marker radius and half the joint's width, widths
//   taken as 0.11 and 0.075 of the leg length (no subject measurements are in a C3D);
// - toes: the toe marker; the root ("pelvis"): the mid-point of the hips;
// - spine: the mid-point of T10 and STRN; neck: of C7 and CLAV; head: of the four head
//   markers;
// - shoulders: the shoulder marker moved down the thorax (neck minus spine) by 0.12 of
//   the shoulder width; elbows: the elbow marker moved toward the neck (normal to the
//   upper arm) by the marker radius and half of 0.2 of the upper arm's length; wrists: the
//   mid-point of the two wrist markers; hands: the finger marker.
//
// These are the centres Plug-in Gait's own recipe finds when it has no subject
// measurements, simplified (no chord function, no wand markers): expect centimetres of
// difference from a solve with measured knee and ankle widths.

#include <mtk/clip.hpp>
#include <mtk/ops/positions_solve.hpp>

#include <string>
#include <vector>

namespace mtk {

// "plug-in-gait" (which reads CMU's spelling too).
std::vector<std::string> marker_set_names();

// The marker set whose markers `names` holds (every marker the centres need), or "" when
// none fits. `missing`, if given, gets what the closest set lacks.
std::string detect_marker_set(const std::vector<std::string>& names, std::vector<std::string>* missing = nullptr);

struct JointCentres {
  PositionsLayout layout;
  std::vector<Vec3> positions;  // frames x joints, frame-major; NaN where a marker it needs was not seen
};

// The joint centres of `set` from the clip's markers. Throws Error(bad_input) naming
// `source` and the missing markers when the set does not fit.
JointCentres joint_centres(const Clip& clip, const std::string& set, double marker_radius_mm, const std::string& source);

// The clip with a skeleton solved from its markers (which it keeps): the centres, their
// gaps filled in time, then the positions solve. `fit` gets the solve's error against the
// centres.
Clip skeleton_from_markers(Clip clip, const std::string& set, double marker_radius_mm, const std::string& source,
                           PositionsFit* fit = nullptr);

}  // namespace mtk
