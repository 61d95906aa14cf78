#include "tasks.hpp"

#include <algorithm>

namespace mtk::cli {

namespace {

std::string dashed(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

void print_task_help(const std::string& synthesizer, const TaskInfo& task) {
  std::cout << "mtk " << synthesizer << " " << task.name << ": " << task.description << "\nOptions:\n";
  for (const auto& o : task.options) {
    std::string flag = "--" + dashed(o.name) + (o.type == OptionType::boolean ? "" : " " + std::string(to_string(o.type)));
    std::cout << "  " << flag << std::string(flag.size() < 28 ? 28 - flag.size() : 1, ' ') << o.help;
    if (!o.default_value.empty()) std::cout << " [" << o.default_value << "]";
    std::cout << "\n";
  }
  std::cout << "  --data PATH                 data file or folder (repeatable)\n"
               "  -o PATH                     output file\n";
}

}  // namespace

int run_synthesizer_task(Context& context, const std::string& synthesizer_name, const std::string& task_name,
                         const std::vector<std::string>& args) {
  const Synthesizer& synthesizer = context.registry.synthesizer(synthesizer_name);
  std::vector<TaskInfo> tasks = synthesizer.tasks();
  auto task = std::find_if(tasks.begin(), tasks.end(), [&](const TaskInfo& t) { return t.name == task_name; });
  if (task == tasks.end()) {
    // Registry::run_task words the error.
    context.registry.run_task(synthesizer, task_name, {}, {}, {}, context.diagnostics, std::cout, std::cerr);
    return 1;
  }
  std::vector<std::filesystem::path> inputs;
  std::filesystem::path output;
  OptionValues options;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string arg = args[i];
    if (arg == "--help" || arg == "-h") {
      print_task_help(synthesizer_name, *task);
      return 0;
    }
    std::string value;
    bool has_value = false;
    if (arg.rfind("--", 0) == 0) {
      arg = arg.substr(2);
      if (auto eq = arg.find('='); eq != std::string::npos) value = arg.substr(eq + 1), arg = arg.substr(0, eq), has_value = true;
    } else if (arg == "-o") {
      arg = "output";
    } else {
      throw Error(ErrorCode::usage, "unexpected argument '" + arg + "' (mtk " + task_name + " " + synthesizer_name + " --help lists the options)");
    }
    std::replace(arg.begin(), arg.end(), '-', '_');
    auto spec = std::find_if(task->options.begin(), task->options.end(), [&](const OptionSpec& o) { return o.name == arg; });
    bool is_flag = spec != task->options.end() && spec->type == OptionType::boolean;
    if (!has_value && is_flag) value = "true", has_value = true;
    if (!has_value) {
      if (i + 1 >= args.size()) throw Error(ErrorCode::usage, "--" + dashed(arg) + " needs a value");
      value = args[++i];
    }
    if (arg == "data") inputs.emplace_back(value);
    else if (arg == "output") output = value;
    else options[arg] = value;  // the registry checks the key and the value
  }
  context.registry.run_task(synthesizer, task_name, inputs, output, options, context.diagnostics, std::cout, std::cerr);
  return 0;
}

}  // namespace mtk::cli
