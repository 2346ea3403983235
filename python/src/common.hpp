#pragma once
// What every part of the module shares: results whose fields are the library
// JSON's, the YAML text of keyword arguments, and long calls run with the GIL
// released and stopped by Ctrl-C (docs/python.md "Long calls").

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "quadtrack/common/parallel.hpp"
#include "quadtrack/common/param_error.hpp"

namespace quadtrack::python {

namespace py = pybind11;

/// A library JSON object as Python values, through the text the CLI prints
/// (json.loads of nlohmann's dump(): the same numbers, bit for bit).
py::object toPython(const nlohmann::json& j);

/// "(480, 640)": an array's shape, for messages.
std::string shapeText(const py::array& a);

/// The flow-style YAML text (JSON, which YAML reads) of keyword arguments, so
/// that they go through the same reader, and get the same messages, as a file.
std::string yamlOfKwargs(const py::kwargs& kwargs);

/// A result: the C++ struct, the library function that writes its JSON, and
/// the JSON as Python values, built on first use. Its attributes are the JSON's
/// fields (quadtrack._results.wrap: objects with attributes, numeric lists as
/// NumPy arrays); to_dict() is the JSON itself, what the CLI's --json prints.
template <typename T>
struct Result {
  T value;
  std::function<nlohmann::json(const T&)> json;
  py::object dict;  // cached
  const py::object& fields() {
    if (!dict) dict = toPython(json(value));
    return dict;
  }
};

py::object wrapValue(const py::handle& value);

template <typename T>
py::class_<Result<T>> bindResult(py::module_& m, const char* name, const char* doc) {
  py::class_<Result<T>> c(m, name, doc);
  c.def("to_dict", [](Result<T>& r) { return toPython(r.json(r.value)); },
        "The result as the library's JSON object: what the CLI's --json prints for the same call.");
  c.def("__getattr__", [](Result<T>& r, const std::string& key) -> py::object {
    const py::dict d = r.fields().template cast<py::dict>();
    if (!d.contains(key)) throw py::attribute_error(std::string(Py_TYPE(py::cast(&r).ptr())->tp_name) + " has no field '" + key + "'");
    return wrapValue(d[key.c_str()]);
  });
  c.def("__dir__", [](Result<T>& r) {
    py::list names;
    for (auto item : r.fields().template cast<py::dict>()) names.append(item.first);
    return names;
  });
  c.def("__repr__", [name](Result<T>& r) {
    return std::string(name) + "(" + py::repr(r.fields()).template cast<std::string>() + ")";
  });
  return c;
}

/// Library field names in messages, renamed to the Python keyword (as the CLI
/// renames them to its flags).
using KeyMap = std::map<std::string, std::string>;
template <typename Body>
auto withKeys(const KeyMap& keys, const Body& body) -> decltype(body()) {
  try {
    return body();
  } catch (const ParamError& e) {
    const auto k = keys.find(e.key());
    if (k == keys.end()) throw;
    throw ParamError(k->second, e.expected(), e.found());
  }
}

/// The controller section's YAML paths (controller.K, controller.dt) and the
/// keywords that set them (K=, dt=).
KeyMap controllerKeywords();

/// Runs `work` in a thread of its own with the GIL released, while this
/// (Python's) thread checks for signals every kSignalPoll. On Ctrl-C it asks
/// the library to stop (requestStop: its next stop point throws Stopped),
/// waits for the work to end and raises KeyboardInterrupt. Python callables
/// that `work` calls (progress) take the GIL themselves.
constexpr std::chrono::milliseconds kSignalPoll{50};

template <typename Work>
auto interruptible(const Work& work) -> decltype(work()) {
  using R = decltype(work());
  std::optional<R> result;
  std::exception_ptr error;
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  bool interrupted = false;
  std::optional<py::error_already_set> signal;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        result.emplace(work());
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      done = true;
      finished.notify_all();
    });
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex);
      if (finished.wait_for(lock, kSignalPoll, [&] { return done; })) break;
      lock.unlock();
      if (interrupted) continue;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        signal.emplace();  // fetches KeyboardInterrupt (or what the handler raised)
        requestStop();
      }
    }
    worker.join();
    if (interrupted) clearStopRequest();
  }
  if (signal) throw *signal;
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

/// A Python callable held so that copies of it (inside std::function, on any
/// thread) never touch its reference count without the GIL.
class PyCallback {
 public:
  explicit PyCallback(py::object f)
      : f_(new py::object(std::move(f)), [](py::object* p) {
          py::gil_scoped_acquire gil;
          delete p;
        }) {}
  template <typename... A>
  void operator()(A&&... args) const {
    py::gil_scoped_acquire gil;
    (*f_)(std::forward<A>(args)...);
  }

 private:
  std::shared_ptr<py::object> f_;
};

void bindCore(py::module_& m);
#ifdef QUADTRACK_WITH_VISION
void bindVision(py::module_& m);
#endif
#ifdef QUADTRACK_WITH_VERIFY
void bindVerify(py::module_& m);
#endif
#ifdef QUADTRACK_WITH_TUNE
void bindTune(py::module_& m);
#endif
#ifdef QUADTRACK_WITH_PHYSICS
void bindPhysics(py::module_& m);
#endif

}  // namespace quadtrack::python
