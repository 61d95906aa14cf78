#include "exr_layout.hpp"

#include <Iex.h>

#include <cstring>

namespace mtk::exr {

Imf::FrameBuffer texture_slices(Imf::PixelType type, char* positions, char* rotations, std::size_t joints, int first_x, int first_row) {
  const std::size_t value_size = type == Imf::HALF ? 2 : 4;
  const std::size_t x_stride = 4 * value_size;
  const std::size_t y_stride = x_stride * joints;
  const std::ptrdiff_t origin = static_cast<std::ptrdiff_t>(first_x) * static_cast<std::ptrdiff_t>(x_stride) +
                                static_cast<std::ptrdiff_t>(first_row) * static_cast<std::ptrdiff_t>(y_stride);
  Imf::FrameBuffer buffer;
  for (std::size_t k = 0; k < 4; ++k) {
    buffer.insert(position_channels[k], Imf::Slice(type, positions + k * value_size - origin, x_stride, y_stride));
    buffer.insert(rotation_channels[k], Imf::Slice(type, rotations + k * value_size - origin, x_stride, y_stride));
  }
  return buffer;
}

std::string channel_list(const Joint& joint) {
  std::string out;
  for (Channel c : joint.channels) {
    if (!out.empty()) out += ' ';
    out += to_string(c);
  }
  return out;
}

bool parse_channel_list(std::string_view text, std::vector<Channel>& channels) {
  channels.clear();
  static constexpr Channel all[] = {Channel::tx, Channel::ty, Channel::tz, Channel::rx, Channel::ry, Channel::rz, Channel::length};
  std::size_t i = 0;
  while (i < text.size()) {
    if (text[i] == ' ') {
      ++i;
      continue;
    }
    std::size_t end = text.find(' ', i);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view word = text.substr(i, end - i);
    bool found = false;
    for (Channel c : all) {
      if (word == to_string(c)) {
        channels.push_back(c);
        found = true;
      }
    }
    if (!found) return false;
    i = end;
  }
  return true;
}

void MemoryOStream::write(const char c[], int n) {
  const std::size_t end = static_cast<std::size_t>(position_) + static_cast<std::size_t>(n);
  if (end > bytes_.size()) bytes_.resize(end);
  std::memcpy(bytes_.data() + position_, c, static_cast<std::size_t>(n));
  position_ = end;
}

bool MemoryIStream::read(char c[], int n) {
  if (n < 0 || position_ > bytes_.size() || bytes_.size() - position_ < static_cast<std::size_t>(n))
    throw Iex::InputExc("unexpected end of file");
  std::memcpy(c, bytes_.data() + position_, static_cast<std::size_t>(n));
  position_ += static_cast<uint64_t>(n);
  return position_ < bytes_.size();
}

}  // namespace mtk::exr
