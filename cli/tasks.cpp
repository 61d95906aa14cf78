#include "tasks.hpp"

#include <algorithm>

namespace mtk::cli {

namespace {

std::string dashed(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

std::string type_name(const OptionSpec& spec) {
  if (spec.type != OptionType::choice) {
    std::string t = to_string(spec.type);
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    return t;
  }
  std::string out;
  for (const auto& c : spec.choices) out += (out.empty() ? "" : "|") + c;
  return out;
}

}  // namespace

void SpecFlags::add(CLI::App& app, const std::vector<OptionSpec>& specs) {
  for (const OptionSpec& spec : specs) {
    std::string names = "--" + dashed(spec.name);
    if (app.get_option_no_throw(names)) continue;
    if (dashed(spec.name) != spec.name) names += ",--" + spec.name;
    std::string& value = values_[spec.name];
    CLI::Option* option =
        spec.type == OptionType::boolean ? app.add_flag(names, value, spec.help) : app.add_option(names, value, spec.help);
    if (spec.type != OptionType::boolean) option->type_name(type_name(spec));
    if (!spec.default_value.empty()) option->default_str(spec.default_value);
    flags_.push_back({spec.name, option});
  }
}

void SpecFlags::collect(OptionValues& into) const {
  for (const auto& [key, option] : flags_)
    if (option->count() > 0) into[key] = values_.at(key);
}

std::vector<TaskCommand> add_task_commands(CLI::App& parent, Context& context, const std::string& task_prefix, bool bench_names) {
  std::vector<TaskCommand> out;
  for (const auto& record : context.registry.plugins()) {
    if (record.plugin->kind() != PluginKind::synthesizer) continue;
    const auto& synthesizer = static_cast<const Synthesizer&>(*record.plugin);
    std::vector<TaskInfo> tasks;
    try {
      tasks = synthesizer.tasks();
    } catch (const std::exception& e) {
      context.diagnostics.warning("synthesizer " + synthesizer.info().name + " could not list its tasks: " + e.what());
      continue;
    }
    for (const TaskInfo& task : tasks) {
      const bool bench_task = task.name.rfind("bench-", 0) == 0;
      if (bench_names ? !bench_task : task.name != task_prefix) continue;
      TaskCommand c{synthesizer.info().name, task.name};
      const std::string name = bench_names ? synthesizer.info().name + "-" + task.name.substr(6) : synthesizer.info().name;
      c.app = parent.add_subcommand(name, task.description);
      c.app->add_option("--data", c.input->paths, "data: motion files, folders or quoted patterns (repeatable)")->type_name("PATH");
      c.app->add_option("-o,--output", *c.output, "output file")->type_name("PATH");
      add_input_options(*c.app, *c.input, "importer option KEY=VALUE for the data; repeatable");
      c.flags->add(*c.app, task.options);
      out.push_back(std::move(c));
    }
  }
  return out;
}

int run_task(Context& context, const std::string& synthesizer, const std::string& task, InputSpec input, const std::string& output,
             const OptionValues& options) {
  context.registry.run_task(context.registry.synthesizer(synthesizer), task, std::move(input), output, options, context.diagnostics,
                            std::cout, std::cerr);
  return 0;
}

int run_parsed_task(Context& context, const std::vector<TaskCommand>& commands) {
  for (const TaskCommand& c : commands) {
    if (!c.app->parsed()) continue;
    OptionValues options;
    c.flags->collect(options);
    return run_task(context, c.synthesizer, c.task, *c.input, *c.output, options);
  }
  return -1;
}

Command add_task_verb(CLI::App& parent, Context& context, const std::string& verb, const std::string& description) {
  CLI::App* app = parent.add_subcommand(verb, description);
  app->require_subcommand(1);
  auto commands = std::make_shared<std::vector<TaskCommand>>(add_task_commands(*app, context, verb, false));
  return {app, [&context, commands] { return run_parsed_task(context, *commands); }};
}

}  // namespace mtk::cli
