#pragma once
// Figures drawn by gnuplot (from Debian's gnuplot-nox), run as a child process
// on a script that the caller writes into "<dir>/plot/". The script names every
// file relative to `dir`, which it finds from its own path (ARG0), so a results
// folder can be moved and its figures redrawn or restyled by hand with
// `gnuplot <dir>/plot/<script>.gp`. When quadtrack runs it, every figure goes
// to "<name>.partial" first (the script's `sfx`) and is renamed only when
// gnuplot succeeded, so a PNG that exists is complete.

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

/// The first lines of every script: `dir` (the results folder, the parent of
/// the script's folder, unless given with -e) and `sfx` (the output suffix).
std::string gnuplotPreamble();

/// A gnuplot string expression for file `name` of the results folder (a path
/// relative to it, e.g. "plot/field_grid.dat").
std::string gnuplotPath(const std::string& name);

/// The expression for figure `name` as `set output` takes it.
std::string gnuplotOutput(const std::string& name);

/// Writes `script` to "<dir>/plot/<script_name>", runs gnuplot on it (its
/// output goes to the script's path + ".log") and renames the figures `names`
/// that it drew to "<dir>/<name>.partial" into place. `dir` must be absolute;
/// report.files name the PNGs under `display_dir` (what the user typed).
/// Throws io::InputError when the script cannot be written; a missing or
/// failing gnuplot, or a figure it did not draw, is reported, not thrown (and
/// then no figure of `names` is left behind).
FigureReport runGnuplotScript(const std::string& dir, const std::string& display_dir,
                              const std::string& script_name, const std::string& script,
                              const std::vector<std::string>& names);

}  // namespace quadtrack::app
