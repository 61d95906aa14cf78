#include "synthesis.hpp"

#include "actions.hpp"
#include "generate.hpp"
#include "settings.hpp"
#include "steer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mtk::vrnn {

namespace {

// A long run is made this many clips at a time when they are handed on as made: as many
// as one batch-generation call takes, so runs up to it make the same bytes as before.
constexpr int clips_per_part = 4096;

// In-betweening (--prime and --target) or path following (--path).
std::vector<Clip> steered(const SynthesisRequest& request, bool follow) {
  const Options& o = request.options;
  const Model model = model_from(o, default_model(o, true));
  require_controls(model, follow ? "--path" : "--target");
  GenerationSettings settings;
  settings.seed = request.seed, settings.count = request.count, settings.threads = threads_of(o);
  settings.temperature = temperature_of(o, model), settings.latent_correlation = latent_correlation_of(o, model);
  settings.decode = DecodeOptions{.smooth_hz = smoothing(o, model), .ground = o.get_bool("ground")};
  settings.decode.trunk_smooth_hz = trunk_smoothing(o, model);
  settings.decode.use_contacts = o.get_bool("planted");
  settings.candidates = static_cast<int>(o.get_int("candidates"));
  settings.action = asks_action(o) ? action_index(model, o.get("action")) : -1;
  settings.action_guidance = action_guidance_of(o, model);
  if (follow && settings.action >= 0 && starts_of_action(model, settings.action).empty())
    throw Error(ErrorCode::usage, "the model keeps no start of the action '" + o.get("action") + "' to begin the path from");
  const double needed = static_cast<double>(request.count) * (static_cast<double>(request.frames + 64) * 5000.0 + 30000.0);
  if (needed > memory_budget_of(o))
    throw Error(ErrorCode::usage, std::to_string(request.count) + " clips of " + std::to_string(request.frames) +
                                      " frames are over the memory budget; raise it with --max-memory MB (or ask for fewer)");
  std::vector<Clip> clips;
  if (follow) {
    if (request.prime || request.target)
      throw Error(ErrorCode::usage, "--path starts where its first row is: it takes no --prime or --target");
    const GroundPath path = read_path(o.get("path"));
    constexpr double pi = 3.14159265358979323846;
    clips = follow_path(model, path_frames(path, request.frames + path_frames_beyond, o.get_number("facing") * pi / 180), request.frames,
                        settings);
  } else {
    if (!request.prime) throw Error(ErrorCode::usage, "--target needs --prime: the motion the transition starts from");
    const Skeleton &a = request.prime->skeleton, &b = request.target->skeleton;
    bool same = a.size() == b.size();
    for (int j = 0; same && j < a.size(); ++j) same = a[j].name == b[j].name && a[j].parent == b[j].parent;
    if (!same)
      throw Error(ErrorCode::bad_input,
                  "the target is on another skeleton than the clip it continues (" + std::to_string(b.size()) + " joints against " +
                      std::to_string(a.size()) + ", or other names): give a target cut from the same rig",
                  SourceLocation{request.target->metadata.source_path, 0, 0});
    const RigMotion past = to_rig(*request.prime, o.get("map")), target = to_rig(*request.target, o.get("map"));
    clips = inbetween(model, past, target, request.frames, static_cast<int>(o.get_int("prime_frames")), o.get_bool("keep_prime"), settings);
  }
  for (std::size_t i = 0; i < clips.size(); ++i) {
    clips[i].metadata.properties.push_back({"vrnn seed", std::to_string(request.seed)});
    clips[i].metadata.properties.push_back({"vrnn sequence", std::to_string(i)});
    clips[i].metadata.properties.push_back({"vrnn steering", follow ? "path " + o.get("path") : "in-between"});
    if (settings.action >= 0) clips[i].metadata.properties.push_back({"vrnn action", o.get("action")});
  }
  return clips;
}

}  // namespace

std::vector<OptionSpec> synthesis_options() {
  std::vector<OptionSpec> options = {model_option};
  options.insert(options.end(), generation_options().begin(), generation_options().end());
  const std::vector<OptionSpec> more = {
      map_option,
      generation_threads_option,
      max_memory_spec,
      {"prime_frames", OptionType::integer, "16", "with --prime: how many of its last frames the model reads", {}, 1, 100000},
      {"keep_prime", OptionType::boolean, "true", "with --prime: the primed clip's frames start the output"},
      {"path", OptionType::path, "",
       "follow this path: a CSV with a header t,x,z (seconds; metres on the ground of the Y-up output, absolute: the first "
       "row is where the root starts); the model steer unless --model says"},
      {"action", OptionType::string, "",
       "generate this action, one the model learned (the bundled action model: walk, jump, kick, dance, martial_arts, "
       "balance); the model action unless --model says"},
      {.name = "guidance",
       .type = OptionType::number,
       .help = "with --action: how strongly generation follows it (classifier-free guidance; 1: the model as it is, 0: "
               "none, the same; default: the model's own, else " +
               number_text(default_action_guidance) + ")",
       .minimum = 0,
       .maximum = 20},
      {"candidates",
       OptionType::integer,
       "1",
       "with --target: each clip is the best of this many drawn (the one whose own arrival is nearest the target)",
       {},
       1,
       1024},
      {"facing",
       OptionType::number,
       "0",
       "with --path: the body faces this many degrees to the left of the direction of travel (90: strafing right)",
       {},
       -180,
       180}};
  options.insert(options.end(), more.begin(), more.end());
  return options;
}

std::vector<Clip> synthesize_clips(const SynthesisRequest& request) {
  const bool follow = request.options.has("path") && !request.options.get("path").empty();
  if (request.target || follow) return steered(request, follow);
  const Model model = model_from(request.options, default_model(request.options, false));
  const int action = asks_action(request.options) ? action_index(model, request.options.get("action")) : -1;
  const std::vector<int> start_pool = action >= 0 ? starts_of_action(model, action) : std::vector<int>{};
  if (action >= 0 && start_pool.empty() && !request.prime)
    throw Error(ErrorCode::usage, "the model keeps no start of the action '" + model.actions[static_cast<std::size_t>(action)] +
                                      "' to begin from: give --prime");
  // A model with actions reads the asked one at every frame; unasked, a clip continues the
  // action of the start it begins from (a primed one reads none).
  // Each clip's action is found once, not at every frame (start_of shuffles the starts).
  std::vector<int> clip_actions;
  if (!model.actions.empty() && action < 0 && !request.prime)
    for (int i = 0; i < request.count; ++i)
      clip_actions.push_back(model.start_actions[static_cast<std::size_t>(start_of(model, request.seed, i))]);
  FrameFeed feed;
  if (!model.actions.empty())
    feed = [&](int sequence, int, float* row) {
      write_action(model, clip_actions.empty() ? action : clip_actions[static_cast<std::size_t>(sequence)], row);
    };
  DecodeOptions decode{.smooth_hz = smoothing(request.options, model), .ground = request.options.get_bool("ground")};
  decode.trunk_smooth_hz = trunk_smoothing(request.options, model);
  decode.use_contacts = request.options.get_bool("planted");
  const int dims = model.config.dims.x;
  // Priming: the clip on the rig, its last frames read by the model, the output placed
  // where the clip is (its own world), continuing from its last frame.
  std::vector<double> prime_rows, read;  // decoded before the generated frames; read by the model
  int prime_frames = 0, kept = 0;
  BodyFrame first = start_frame();
  if (request.prime) {
    if (!request.registry) throw Error(ErrorCode::internal, "priming needs the registry");
    const RigMotion rig = to_rig(*request.prime, request.options.get("map"));
    const int n = rig.frames();
    if (n < 2) throw Error(ErrorCode::bad_input, "a clip to continue needs at least 2 frames", SourceLocation{rig.source, 0, 0});
    const std::vector<double> all = features_of(model, rig);
    prime_frames = std::min<int>(n, static_cast<int>(request.options.get_int("prime_frames")));
    read.assign(all.end() - static_cast<std::ptrdiff_t>(prime_frames) * dims, all.end());
    with_action(model, action, read);
    // Without the clip in the output, decode from its last frame (the continuation's
    // velocities are relative to it) and drop that frame afterwards.
    kept = request.options.get_bool("keep_prime") ? n : 1;
    prime_rows.assign(all.end() - static_cast<std::ptrdiff_t>(kept) * dims, all.end());
    first = body_frames(rig)[static_cast<std::size_t>(n - kept)];
  }
  const int threads = threads_of(request.options);
  // What a part of the run holds while it is made (measured: 4.7 KB per frame of one
  // clip, 90 KB per 16-frame clip with its file), against the budget, before any of it.
  const int part = request.emit ? std::min(request.count, clips_per_part) : request.count;
  const double needed = static_cast<double>(part) * (static_cast<double>(request.frames + kept) * 5000.0 + 30000.0);
  const double budget = memory_budget_of(request.options);
  if (needed > budget) {
    char text[256];
    std::snprintf(text, sizeof text, "%d clips of %d frames need about %.0f MB at once, over the memory budget of %.0f MB", part,
                  request.frames, std::ceil(needed / 1e6), budget / 1e6);
    throw Error(ErrorCode::usage, std::string(text) + "; raise it with --max-memory MB (or ask for fewer frames)");
  }
  std::vector<Clip> clips;
  double worst = 0, mean = 0;
  for (int part_first = 0; part_first < request.count; part_first += part) {
    const int part_count = std::min(part, request.count - part_first);
    const Eigen::MatrixXd features =
        generate_features(model, part_count, request.frames, request.seed, read, request.prime ? prime_frames : 0,
                          temperature_of(request.options, model), threads, part_first, latent_correlation_of(request.options, model), feed,
                          start_pool, action >= 0 ? action_guidance_of(request.options, model) : 0.0);
    std::vector<Decoded> decoded = decode_sequences(model, features, request.frames, first, decode, threads, prime_rows);
    for (int k = 0; k < part_count; ++k) {
      const int i = part_first + k;
      Decoded& d = decoded[static_cast<std::size_t>(k)];
      const int total = d.clip.motion.frame_count();
      if (request.prime && kept == 1) d.clip.motion = d.clip.motion.slice(1, total);
      Clip& clip = d.clip;
      clip.metadata.properties.push_back({"vrnn seed", std::to_string(request.seed)});
      clip.metadata.properties.push_back({"vrnn sequence", std::to_string(i)});
      if (!request.prime && model.start_count() > 0)
        clip.metadata.properties.push_back({"vrnn start", std::to_string(start_of(model, request.seed, i, start_pool))});
      if (action >= 0) clip.metadata.properties.push_back({"vrnn action", model.actions[static_cast<std::size_t>(action)]});
      if (model.kind == FeatureKind::positions) {
        clip.metadata.properties.push_back({"pose fit mean error (m)", std::to_string(d.fit_mean)});
        clip.metadata.properties.push_back({"pose fit max error (m)", std::to_string(d.fit_max)});
      }
      worst = std::max(worst, d.fit_max);
      mean += d.fit_mean / request.count;
      if (request.emit)
        request.emit(std::move(clip));
      else
        clips.push_back(std::move(clip));
    }
  }
  if (model.kind == FeatureKind::positions) {
    char text[160];
    std::snprintf(text, sizeof text, "pose fit to the rig skeleton: mean joint error %.1f mm, max %.1f mm", mean * 1000, worst * 1000);
    request.diagnostics.note(text);
  }
  return clips;
}

}  // namespace mtk::vrnn
