// mtk plugins: every registered plugin, where it came from, and what it takes.
#include "cli.hpp"

namespace mtk::cli {

Command add_plugins(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("plugins", "list importers, exporters, filters and synthesizers with their options");
  return {app, [&context] {
            const Registry& registry = context.registry;
            for (PluginKind kind : {PluginKind::importer, PluginKind::exporter, PluginKind::filter, PluginKind::synthesizer}) {
              bool any = false;
              for (const auto& r : registry.plugins()) {
                if (r.plugin->kind() != kind) continue;
                if (!any) std::cout << to_string(kind) << "s:\n";
                any = true;
                const PluginInfo& info = r.plugin->info();
                std::cout << "  " << info.name;
                if (!info.extensions.empty()) {
                  std::cout << "  [";
                  for (std::size_t e = 0; e < info.extensions.size(); ++e) std::cout << (e ? " " : "") << "." << info.extensions[e];
                  std::cout << "]";
                }
                std::cout << "  " << info.description << "\n";
                std::cout << "      from " << r.origin << " (" << r.library << " " << r.version << ")\n";
                for (const auto& o : info.options) {
                  std::cout << "      --opt " << o.name << "=<" << to_string(o.type) << ">";
                  if (!o.default_value.empty()) std::cout << " (default " << o.default_value << ")";
                  std::cout << "  " << o.help;
                  if (!o.choices.empty()) {
                    std::cout << " {";
                    for (std::size_t c = 0; c < o.choices.size(); ++c) std::cout << (c ? "|" : "") << o.choices[c];
                    std::cout << "}";
                  }
                  std::cout << "\n";
                }
              }
            }
            if (!registry.failures().empty()) {
              std::cout << "refused:\n";
              for (const auto& f : registry.failures()) std::cout << "  " << f.path << ": " << f.reason << "\n";
            }
            return 0;
          }};
}

}  // namespace mtk::cli
