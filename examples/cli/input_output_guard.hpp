// Refuses, before a command runs, an output that would overwrite or lie among its inputs: an
// output path that is an input, lies inside an input folder, or is a folder holding an input.
// `aging build-model --population P --out-dir P` once deleted the population it was reading.
//
// Which options are outputs is a naming convention of the command line, checked here for every
// command at once: "--out", "--out-*", "OUT" and the names in outputOptionNames(). Every other
// option value that names an existing file or folder is an input. A new output option must follow
// the convention (docs/contributing.md).
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace morphage_cli {

inline const std::vector<std::string>& outputOptionNames() {
  static const std::vector<std::string> names = {"--out",     "OUT",           "--report", "--weights-dir", "--vertex-colors",
                                                 "--picture", "--png",         "--overlay", "--grid-out",   "--grad"};
  return names;
}

inline bool isOutputOption(const std::string& name) {
  if (name.rfind("--out-", 0) == 0) return true;
  for (const auto& n : outputOptionNames())
    if (n == name) return true;
  return false;
}

namespace detail {

struct NamedPath {
  std::string option, value, resolved;
  bool exists = false, directory = false;
};

/// The absolute, symlink-free form of `p` (its missing tail kept as written); "" when the
/// filesystem cannot say (a loop, an over-long name: the command's own error reports those).
inline std::string resolvedPath(const std::string& p) {
  std::error_code ec;
  const std::filesystem::path r = std::filesystem::weakly_canonical(std::filesystem::absolute(p, ec), ec);
  return ec ? std::string() : r.lexically_normal().string();
}

inline bool isInside(const std::string& inner, const std::string& outer) {
  if (outer.empty() || inner.size() <= outer.size() || inner.compare(0, outer.size(), outer) != 0) return false;
  return outer.back() == '/' || inner[outer.size()] == '/';
}

inline void collectPaths(CLI::App* app, std::vector<NamedPath>& inputs, std::vector<NamedPath>& outputs) {
  for (const CLI::Option* opt : app->get_options()) {
    if (opt->count() == 0 || opt->get_type_size() == 0) continue;  // flags hold no paths
    const std::string name = opt->get_name();
    const bool output = isOutputOption(name);
    for (const std::string& value : opt->results()) {
      if (value.empty()) continue;
      std::error_code ec;
      const auto st = std::filesystem::status(value, ec);
      NamedPath p{name, value, std::string(), std::filesystem::exists(st), std::filesystem::is_directory(st)};
      if (!output && !p.exists) continue;  // a number, a name, a missing input (reported by the command)
      p.resolved = resolvedPath(value);
      if (p.resolved.empty()) continue;
      (output ? outputs : inputs).push_back(p);
    }
  }
  for (CLI::App* sub : app->get_subcommands()) collectPaths(sub, inputs, outputs);
}

}  // namespace detail

/// Throws CLI::ValidationError (exit 2) naming both options when an output of the parsed command
/// is an input, lies inside an input folder, or holds an input. Nothing has been read or written.
inline void refuseOutputsOverInputs(CLI::App& app) {
  std::vector<detail::NamedPath> inputs, outputs;
  detail::collectPaths(&app, inputs, outputs);
  for (const auto& o : outputs)
    for (const auto& i : inputs) {
      std::error_code ec;
      const bool same = o.resolved == i.resolved || (o.exists && std::filesystem::equivalent(o.value, i.value, ec));
      std::string why;
      if (same) why = "is also the input given to " + i.option;
      else if (i.directory && detail::isInside(o.resolved, i.resolved)) why = "lies inside the input folder " + i.value + " (" + i.option + ")";
      else if (detail::isInside(i.resolved, o.resolved)) why = "holds the input " + i.value + " (" + i.option + ")";
      if (!why.empty())
        throw CLI::ValidationError(o.option, "'" + o.value + "' " + why +
                                                 "; refusing to write there, so no input is overwritten (choose another output)");
    }
  // Two outputs on one path would overwrite each other.
  for (std::size_t a = 0; a < outputs.size(); ++a)
    for (std::size_t b = a + 1; b < outputs.size(); ++b)
      if (outputs[a].resolved == outputs[b].resolved)
        throw CLI::ValidationError(outputs[b].option, "'" + outputs[b].value + "' is also the output of " + outputs[a].option);
}

}  // namespace morphage_cli
