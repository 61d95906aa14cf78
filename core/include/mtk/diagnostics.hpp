#pragma once
// How importers, filters, exporters and tasks report what does not stop them: warnings
// (the CLI prints them, Python raises mtk.Warning) and notes.

#include <string>
#include <vector>

namespace mtk {

// Warnings that do not stop an operation (e.g. "file has more motion lines than declared").
class Diagnostics {
 public:
  virtual ~Diagnostics() = default;
  virtual void warning(const std::string& message) = 0;
  // Something the user should know that is not a problem (a fit error, a skipped file).
  virtual void note(const std::string& message) { (void)message; }
};

class CollectedDiagnostics : public Diagnostics {
 public:
  void warning(const std::string& message) override { warnings.push_back(message); }
  void note(const std::string& message) override { notes.push_back(message); }
  std::vector<std::string> warnings, notes;
};

}  // namespace mtk
