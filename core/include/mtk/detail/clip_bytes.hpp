#pragma once
// A clip as bytes and back, exactly (every double bit for bit): how a clip read in a child
// process (crash isolation, see isolated.hpp) reaches its parent. The decoder trusts
// nothing: every count is checked against the bytes left before anything is allocated.

#include <mtk/clip.hpp>
#include <mtk/diagnostics.hpp>

#include <string>
#include <string_view>

namespace mtk {

std::string encode_clip(const Clip& clip);
// Throws Error(bad_input) naming `what` when the bytes are no encoded clip, are cut short,
// or describe more than they hold; the clip is validated.
Clip decode_clip(std::string_view bytes, const std::string& what);

// Warnings and notes, in order, for the same road.
std::string encode_diagnostics(const CollectedDiagnostics& diagnostics);
// Replays them into `out`; returns the bytes consumed.
std::size_t replay_diagnostics(std::string_view bytes, Diagnostics& out, const std::string& what);

}  // namespace mtk
