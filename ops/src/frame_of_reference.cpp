#include <mtk/ops/frame_of_reference.hpp>

#include <mtk/clip_ops.hpp>

namespace mtk {

Clip to_unit(Clip clip, const LengthUnit& unit) {
  scale_lengths(clip, clip.metadata.metres_per_unit / unit.metres);
  clip.metadata.metres_per_unit = unit.metres;
  clip.metadata.unit_name = unit.name;
  clip.metadata.unit_guessed = false;
  return clip;
}

Clip to_metres(Clip clip) { return to_unit(std::move(clip), *parse_length_unit("m")); }

Clip to_up_axis(Clip clip, UpAxis up) {
  change_basis(clip, up_axis_conversion(clip.metadata.up, up));
  clip.metadata.up = up;
  return clip;
}

}  // namespace mtk
