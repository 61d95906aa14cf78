#pragma once
// Biovision BVH: a HIERARCHY of ROOT/JOINT/End Site blocks with OFFSET and CHANNELS, then
// MOTION with one line of channel values per frame (angles in degrees).

#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/options.hpp>

namespace mtk::bvh {

struct ReadSettings {
  std::string unit = "auto";  // m, cm, mm, in, ft, cmu, a number of metres, or auto (the plugin's "unit" option)
  std::string up = "y";
  int threads = 1;           // motion rows of large files are parsed on this many threads
  double max_memory_mb = 0;  // what the motion may take; 0: motion_budget_bytes' default
  double fps = 0;            // frame rate instead of the header's (0: the header's)
};

Clip read(const InputSource& source, const ReadSettings& settings, Diagnostics& diagnostics);

struct WriteSettings {
  std::string rotation_order = "source";  // or XYZ, ZXY, ...: outermost first, as BVH lists it
  int precision = 6;                      // decimals of every value
};

void write(const Clip& clip, std::ostream& out, const WriteSettings& settings, Diagnostics& diagnostics);

}  // namespace mtk::bvh
