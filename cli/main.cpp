// mtk: the motion toolkit command line.
#include "cli.hpp"

#include <mtk/mtk.hpp>
#include <mtk/detail/suggest.hpp>

#include <unistd.h>

namespace mtk::cli {

void StderrDiagnostics::warning(const std::string& message) {
  if (!quiet_) std::cerr << "mtk: warning: " << printable(message) << "\n";
}

void StderrDiagnostics::note(const std::string& message) {
  if (!quiet_) std::cerr << "mtk: note: " << printable(message) << "\n";
}

bool declares(const Plugin* plugin, const std::string& key) {
  if (!plugin) return false;
  for (const auto& o : plugin->info().options)
    if (o.name == key) return true;
  return false;
}

namespace {

std::string option_names(const Plugin* plugin) {
  if (!plugin) return "";
  std::string out;
  for (const auto& o : plugin->info().options) out += (out.empty() ? "" : ", ") + o.name;
  return std::string(to_string(plugin->kind())) + " " + plugin->info().name + ": " + (out.empty() ? "none" : out);
}

// After CLI11 refused the command line: a mistyped subcommand or option, named with the
// closest real one ("did you mean convert?"); empty when nothing is close.
std::string command_line_hint(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> commands;
  std::vector<CLI::App*> subs = app.get_subcommands([](const CLI::App*) { return true; });
  for (const CLI::App* sub : subs) commands.push_back(sub->get_name());
  CLI::App* chosen = nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (!chosen && !word.empty() && word[0] != '-') {
      CLI::App* sub = nullptr;
      for (CLI::App* candidate : subs)
        if (candidate->get_name() == word) sub = candidate;
      if (!sub) {
        const std::string near = closest_name(word, commands);
        return near.empty() ? "" : "'" + word + "' is no command; did you mean '" + near + "'?";
      }
      chosen = sub;
      continue;
    }
    if (chosen && word.rfind("--", 0) == 0 && word.size() > 2) {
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

}  // namespace

void route_options(const std::vector<std::string>& assignments, const Plugin* importer, const Plugin* exporter,
                   OptionValues& importer_options, OptionValues& exporter_options, const Registry* registry) {
  for (const std::string& text : assignments) {
    OptionValues one;
    parse_option_assignment(text, one);
    auto [key, value] = *one.begin();
    if (key.rfind("in.", 0) == 0) {
      importer_options[key.substr(3)] = value;
      continue;
    }
    if (key.rfind("out.", 0) == 0) {
      exporter_options[key.substr(4)] = value;
      continue;
    }
    bool to_importer = declares(importer, key);
    bool to_exporter = declares(exporter, key);
    if (!to_importer && !to_exporter) {
      std::string known = option_names(importer);
      std::string other = option_names(exporter);
      if (!other.empty()) known += (known.empty() ? "" : "; ") + other;
      std::string filters;
      if (registry)
        for (const auto& r : registry->plugins())
          if (r.plugin->kind() == PluginKind::filter && declares(r.plugin.get(), key)) filters += (filters.empty() ? "" : ", ") + r.plugin->info().name;
      if (!filters.empty())
        throw Error(ErrorCode::usage, "'" + key + "' is an option of the " + filters + " filter, given with the filter: --filter " +
                                          filters.substr(0, filters.find(',')) + ":" + text);
      throw Error(ErrorCode::usage, "no plugin here takes option '" + key + "' (" + known + ")");
    }
    if (to_importer) importer_options[key] = value;
    if (to_exporter) exporter_options[key] = value;
  }
}

void add_skeleton_option(const std::string& skeleton, const Importer& importer, OptionValues& importer_options) {
  if (skeleton.empty()) return;
  if (!declares(&importer, "skeleton"))
    throw Error(ErrorCode::usage, "--skeleton applies to formats with a separate skeleton file (ASF/AMC); the " +
                                      importer.info().name + " importer takes none");
  importer_options["skeleton"] = skeleton;
}

}  // namespace mtk::cli

int main(int argc, char** argv) {
  using namespace mtk;
  cli::Context context;
  CLI::App app{"mtk - motion toolkit: read, convert, clean and generate motion capture"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("mtk ") + MTK_VERSION);
  app.add_option("--plugin-path", context.plugin_paths, "extra plugin library or folder (repeatable)")->type_name("PATH");
  app.add_flag("-q,--quiet", context.quiet, "no warnings");

  std::vector<cli::Command> commands = {
      cli::add_convert(app, context),
      cli::add_filter(app, context),
      cli::add_info(app, context),
      cli::add_plugins(app, context),
      cli::add_bench(app, context),
      cli::add_synth(app, context),
      cli::add_train(app, context),
      cli::add_eval(app, context),
      cli::add_features(app, context),
      cli::add_render(app, context),
      cli::add_plot(app, context),
      cli::add_view(app, context),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int status = app.exit(e);
    if (status != 0)
      if (const std::string hint = cli::command_line_hint(app, argc, argv); !hint.empty()) std::cerr << "mtk: " << hint << "\n";
    return status == 0 ? 0 : 1;
  }

  try {
    remove_temporaries_on_signals();
    load_plugins(context.registry, std::vector<std::filesystem::path>(context.plugin_paths.begin(), context.plugin_paths.end()));
    for (const auto& failure : context.registry.failures())
      context.diagnostics.warning("plugin refused: " + failure.to_string());
    for (const auto& command : commands)
      if (command.app->parsed()) return command.run();
  } catch (const Error& e) {
    std::cerr << "mtk: " << e.what() << "\n";
    return exit_status(e.code());
  } catch (const std::exception& e) {
    std::cerr << "mtk: internal error: " << e.what() << "\n";
    return 2;
  }
  return 1;
}
