// mtk: the motion toolkit command line.
#include <malloc.h>
#include "cli.hpp"

#include <mtk/detail/suggest.hpp>
#include <mtk/mtk.hpp>

#include <unistd.h>

namespace mtk::cli {

void StderrDiagnostics::warning(const std::string& message) {
  if (!quiet_) std::cerr << "mtk: warning: " << printable(message) << "\n";
}

void StderrDiagnostics::note(const std::string& message) {
  if (!quiet_) std::cerr << "mtk: note: " << printable(message) << "\n";
}

namespace {

// After CLI11 refused the command line: a mistyped subcommand or option, named with the
// closest real one ("did you mean convert?"); empty when nothing is close.
std::string command_line_hint(CLI::App& app, int argc, char** argv) {
  CLI::App* chosen = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    std::vector<CLI::App*> subs = chosen->get_subcommands([](const CLI::App*) { return true; });
    if (!word.empty() && word[0] != '-' && !subs.empty()) {
      CLI::App* sub = nullptr;
      std::vector<std::string> names;
      for (CLI::App* candidate : subs) {
        names.push_back(candidate->get_name());
        if (candidate->get_name() == word) sub = candidate;
      }
      if (sub) {
        chosen = sub;
        continue;
      }
      const std::string near = closest_name(word, names);
      const std::string what = chosen == &app ? "command" : "subcommand of '" + chosen->get_name() + "'";
      return near.empty() ? "" : "'" + word + "' is no " + what + "; did you mean '" + near + "'?";
    }
    if (chosen != &app && word.rfind("--", 0) == 0 && word.size() > 2) {
      const std::string name = word.substr(2, word.find('=') == std::string::npos ? std::string::npos : word.find('=') - 2);
      if (chosen->get_option_no_throw("--" + name) || app.get_option_no_throw("--" + name)) continue;
      std::vector<std::string> options;
      for (const CLI::Option* o : chosen->get_options())
        for (const std::string& long_name : o->get_lnames()) options.push_back(long_name);
      const std::string near = closest_name(name, options);
      if (!near.empty()) return "'--" + name + "' is no option of '" + chosen->get_name() + "'; did you mean '--" + near + "'?";
    }
  }
  return "";
}

// --plugin-path values, read before CLI11 parses the command line (see main).
std::vector<std::filesystem::path> plugin_paths_of(int argc, char** argv) {
  std::vector<std::filesystem::path> out;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;
    if (word == "--plugin-path" && i + 1 < argc)
      out.emplace_back(argv[++i]);
    else if (word.rfind("--plugin-path=", 0) == 0)
      out.emplace_back(word.substr(14));
  }
  return out;
}

}  // namespace

}  // namespace mtk::cli

int main(int argc, char** argv) {
  using namespace mtk;
  // Freed buffers stay with the process for the next clip instead of going back to the
  // kernel: glibc maps blocks over 32 MB itself and returns the heap's top beyond a few MB,
  // so every clip's motion arrays were faulted in page by page again, which on a virtual
  // machine cost more than the work (retargeting 01_01 onto a Mixamo rig: 42 ms, 5.7 ms with
  // this). Peak memory is unchanged; memory held after a peak is returned past 512 MB.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  cli::Context context;
  CLI::App app{"mtk - motion toolkit: read, convert, clean and generate motion capture"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("mtk ") + MTK_VERSION);
  app.add_option("--plugin-path", context.plugin_paths, "extra plugin library or folder (repeatable)")->type_name("PATH");
  app.add_flag("-q,--quiet", context.quiet, "no warnings");
  app.add_flag("--timings", context.timings.enabled,
               "print where the time went when the command ends: each phase (read, filters, write...), CPU time, peak memory");

  // The plugins come first: synthesizers' options and tasks become flags and subcommands,
  // so `mtk train vrnn --help` is built from the plugin's specs like any other help.
  try {
    load_plugins(context.registry, cli::plugin_paths_of(argc, argv));
    context.timings.lap("load plugins");
  } catch (const Error& e) {
    std::cerr << "mtk: " << e.what() << "\n";
    return exit_status(e.code());
  }

  std::vector<cli::Command> commands = {
      cli::add_convert(app, context),  cli::add_filter(app, context), cli::add_info(app, context),  cli::add_plugins(app, context),
      cli::add_bench(app, context),    cli::add_synth(app, context),  cli::add_train(app, context), cli::add_eval(app, context),
      cli::add_features(app, context), cli::add_render(app, context), cli::add_plot(app, context),  cli::add_view(app, context),
  };
  // -q and --plugin-path may come anywhere, after `synth vrnn` too.
  std::function<void(CLI::App&)> fall_through = [&](CLI::App& parent) {
    for (CLI::App* sub : parent.get_subcommands([](const CLI::App*) { return true; })) {
      sub->fallthrough();
      fall_through(*sub);
    }
  };
  fall_through(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int status = app.exit(e);
    if (status != 0)
      if (const std::string hint = cli::command_line_hint(app, argc, argv); !hint.empty()) std::cerr << "mtk: " << hint << "\n";
    return status == 0 ? 0 : 1;
  }

  // What the command did not lap itself is one phase named after it.
  std::string command_name;
  const std::size_t laps_before = context.timings.phase_count();
  auto report_timings = [&] {
    if (!context.timings.enabled) return;
    if (context.timings.phase_count() == laps_before)
      context.timings.lap(command_name);
    else if (context.timings.since_lap() > 1e-3)
      context.timings.lap("the rest");
    context.timings.print(std::cerr);
  };
  int status = 1;
  try {
    remove_temporaries_on_signals();
    for (const auto& failure : context.registry.failures()) context.diagnostics.warning("plugin refused: " + failure.to_string());
    for (const auto& command : commands) {
      if (!command.app->parsed()) continue;
      command_name = command.app->get_name();
      for (const CLI::App* sub : command.app->get_subcommands()) command_name += " " + sub->get_name();
      status = command.run();
      break;
    }
  } catch (const Error& e) {
    std::cerr << "mtk: " << e.what() << "\n";
    status = exit_status(e.code());
  } catch (const std::exception& e) {
    std::cerr << "mtk: internal error: " << e.what() << "\n";
    status = 2;
  }
  report_timings();
  return status;
}
