#pragma once
// Channel helpers the support operations share (not installed).

#include <mtk/skeleton.hpp>

#include <algorithm>
#include <vector>

namespace mtk {

// A joint given an animated translation track needs all three channels: the missing ones
// are added in front, as BVH lists position channels first.
inline void add_translation_channels(Joint& joint) {
  std::vector<Channel> missing;
  for (Channel c : {Channel::tx, Channel::ty, Channel::tz})
    if (std::find(joint.channels.begin(), joint.channels.end(), c) == joint.channels.end()) missing.push_back(c);
  joint.channels.insert(joint.channels.begin(), missing.begin(), missing.end());
}

}  // namespace mtk
