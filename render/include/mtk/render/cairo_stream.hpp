#pragma once
// Cairo writes PNG and vector output through a callback; this one appends to a std::ostream
// (an OutputSink's stream) and reports a failed write back to Cairo. Header-only: only the
// plugins that draw (image, the VRNN's plots) include it, and they link Cairo themselves.

#include <cairo.h>

#include <ostream>

namespace mtk {

// The closure is the std::ostream*.
inline cairo_status_t write_to_ostream(void* closure, const unsigned char* data, unsigned int length) {
  auto* out = static_cast<std::ostream*>(closure);
  out->write(reinterpret_cast<const char*>(data), length);
  return *out ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

}  // namespace mtk
