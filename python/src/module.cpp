// The extension quadtrack._quadtrack: the core at the top, one submodule per
// optional component that was built (vision, verify, tune, physics).

#include "python/src/common.hpp"
#include "quadtrack/control/controller.hpp"

#include "quadtrack/common/printable.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::python {

py::object toPython(const nlohmann::json& j) {
  // Never destroyed: a static py::object would be released after Python finalised.
  static const auto* loads = new py::object(py::module_::import("json").attr("loads"));
  return (*loads)(j.dump());
}

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string yamlOfKwargs(const py::kwargs& kwargs) {
  return py::module_::import("quadtrack._results").attr("flow_text")(kwargs).cast<std::string>();
}

KeyMap controllerKeywords() {
  const auto keyword = [](auto member) {
    return KeyMap::value_type(fields::join(kControllerSection, fields::keyOf(member)), fields::keyOf(member));
  };
  return {keyword(&ControllerParams::K), keyword(&ControllerParams::dt_s)};
}

py::object wrapValue(const py::handle& value) {
  static const auto* wrap = new py::object(py::module_::import("quadtrack._results").attr("wrap"));
  return (*wrap)(value);
}

}  // namespace quadtrack::python

PYBIND11_MODULE(_quadtrack, m) {
  namespace py = pybind11;
  using namespace quadtrack;
  m.doc() = "quadtrack's libraries: the core at the top, vision, verify, tune, physics below";
  // Bad input is a ValueError with the CLI's one line: the file, the key, what
  // was expected and what was found (without the CLI's "quadtrack: " prefix).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const ParamError& e) {
      PyErr_SetString(PyExc_ValueError, printable(e.what()).c_str());
    } catch (const Stopped& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    }
  });
  m.attr("with_vision") = false;
  m.attr("with_verify") = false;
  m.attr("with_tune") = false;
  m.attr("with_physics") = false;
  python::bindCore(m);
#ifdef QUADTRACK_WITH_VISION
  {
    py::module_ sub = m.def_submodule("vision", "The ceiling camera (OpenCV, Ceres)");
    python::bindVision(sub);
    m.attr("with_vision") = true;
  }
#endif
#ifdef QUADTRACK_WITH_VERIFY
  {
    py::module_ sub = m.def_submodule("verify", "Reach envelopes, Lyapunov decrease, certificates");
    python::bindVerify(sub);
    m.attr("with_verify") = true;
  }
#endif
#ifdef QUADTRACK_WITH_TUNE
  {
    py::module_ sub = m.def_submodule("tune", "Leg calibration and gain tuning (Ceres, NLopt)");
    python::bindTune(sub);
    m.attr("with_tune") = true;
  }
#endif
#ifdef QUADTRACK_WITH_PHYSICS
  {
    py::module_ sub = m.def_submodule("physics", "The walk under MuJoCo");
    python::bindPhysics(sub);
    m.attr("with_physics") = true;
  }
#endif
}
