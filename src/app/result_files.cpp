#include "quadtrack/app/result_files.hpp"

#include <filesystem>

#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/io/files.hpp"

namespace quadtrack::app {

WrittenFiles writeResultFiles(const std::string& dir, bool draw, const ResultFiles& files) {
  WrittenFiles written;
  for (const auto& [name, content] : files.texts) {
    io::writeFileAtomic(io::joinPath(dir, name), content);
    written.files.push_back(io::joinPath(dir, name));
  }
  if (!draw) return written;
  const auto fail = [&](const std::string& error) {
    if (written.error.empty()) written.error = error;
  };
  if (!files.figures.empty()) {
    const std::string abs = std::filesystem::absolute(dir).lexically_normal().string();
    const FigureReport fig =
        runGnuplotScript(abs, dir, files.script_name, files.script, files.figures);
    written.files.insert(written.files.end(), fig.files.begin(), fig.files.end());
    if (!fig.drawn) fail(files.figures_label + " not drawn: " + fig.error);
  }
  for (const ResultFiles::Video& video : files.videos) {
    const std::string path = io::joinPath(dir, video.name);
    const std::string why = video.write(path);
    if (why.empty())
      written.files.push_back(path);
    else
      fail(video.label + " not written: " + why);
  }
  return written;
}

}  // namespace quadtrack::app
