#pragma once
// The files an optional component adds to a results folder (the walk under
// MuJoCo, the closed loop): texts written as they are, gnuplot figures from
// one script, and videos, each written by the component that knows how. The
// component builds the list; writeResultFiles writes it in order.

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace quadtrack::app {

struct ResultFiles {
  /// (name, content), written first, in this order.
  std::vector<std::pair<std::string, std::string>> texts;
  /// The figures: a gnuplot script (plot/<script_name>) drawing `figures`;
  /// `figures_label` names them in an error ("physics figures").
  std::string figures_label, script_name, script;
  std::vector<std::string> figures;
  struct Video {
    std::string name;   // the file in the folder
    std::string label;  // in an error ("physics animation")
    /// Writes the video to `path`; returns "" or why not.
    std::function<std::string(const std::string& path)> write;
  };
  std::vector<Video> videos;
};

struct WrittenFiles {
  std::vector<std::string> files;  // the paths written, in order
  /// The first figure or video that failed: "<label> not drawn: why" or
  /// "<label> not written: why"; empty when all were.
  std::string error;
};

/// Writes the texts into `dir`, and with `draw` the figures and the videos.
/// Throws io::InputError when a text cannot be written; a figure or video
/// that fails is reported (WrittenFiles::error), not thrown.
WrittenFiles writeResultFiles(const std::string& dir, bool draw, const ResultFiles& files);

}  // namespace quadtrack::app
