#pragma once
// Figures drawn by gnuplot (from Debian's gnuplot-nox), run as a child process
// on a script that the caller writes. Every figure is drawn to
// "<dir>/<name>.partial" and renamed only when gnuplot succeeded, so a PNG
// that exists is complete.

#include <string>
#include <vector>

namespace quadtrack::app {

struct FigureReport {
  bool drawn = false;
  std::vector<std::string> files;  // PNG paths written
  std::string error;               // why not drawn (gnuplot missing or failed)
};

/// A gnuplot single-quoted string.
std::string gnuplotQuoted(const std::string& s);

/// Where the script must draw figure `name` of folder `dir` (quoted for gnuplot).
std::string gnuplotPartialOutput(const std::string& dir, const std::string& name);

/// Writes `script` to `script_path`, runs gnuplot on it (its output goes to
/// `script_path` + ".log") and renames the figures `names` that it drew to
/// "<dir>/<name>.partial" into place. `dir` must be absolute (the script's
/// paths are); report.files name the PNGs under `display_dir` (what the user
/// typed). Throws io::InputError when the script cannot be written; a missing
/// or failing gnuplot, or a figure it did not draw, is reported, not thrown
/// (and then no figure of `names` is left behind).
FigureReport runGnuplotScript(const std::string& dir, const std::string& display_dir,
                              const std::string& script_path, const std::string& script,
                              const std::vector<std::string>& names);

}  // namespace quadtrack::app
