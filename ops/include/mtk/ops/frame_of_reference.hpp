#pragma once
// A clip's lengths in another unit and its up axis changed, its metadata kept in step.

#include <mtk/clip.hpp>
#include <mtk/units.hpp>

namespace mtk {

// The same physical size in `unit` (metres per unit and name recorded).
Clip to_unit(Clip clip, const LengthUnit& unit);
// Metres, as the VRNN's features and most engines want.
Clip to_metres(Clip clip);
// Y-up or Z-up, right-handed (a change of basis; channel values keep their meaning).
Clip to_up_axis(Clip clip, UpAxis up);

}  // namespace mtk
