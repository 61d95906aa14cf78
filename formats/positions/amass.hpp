#pragma once
// AMASS .npz files: SMPL-family parameters (poses, trans, betas, gender, frame rate) made
// into a clip with the user's own body model file (SMPL, SMPL-H or SMPL-X, as .npz), whose
// licence forbids shipping it: the joints' rest positions come from the model's joint
// regressor applied to its template shaped by the betas, the rotations are the poses'
// axis-angles, the root moves by trans. Z up, metres, as AMASS stores them.

#include <mtk/clip.hpp>
#include <mtk/diagnostics.hpp>
#include <mtk/npy.hpp>

#include <string>

namespace mtk::positions {

// True for an archive that holds SMPL-family parameters (poses or root_orient, and trans).
bool is_amass(const npy::ArchiveReader& archive);

// `body_model`: the path the user gave (--opt body_model=), or empty: then Error(usage)
// says which model file the motion needs. Throws Error(bad_input) naming the file for
// missing or misshapen arrays in either.
Clip read_amass(const npy::ArchiveReader& archive, const std::string& source, const std::string& body_model, Diagnostics& diagnostics);

}  // namespace mtk::positions
