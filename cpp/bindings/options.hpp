// Binds a plain options struct as a keyword-constructible Python class with read-only fields, a
// readable repr and validation at construction (ValueError naming the option).
#pragma once

#include <pybind11/pybind11.h>

#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace swarmtrack::bindings {

namespace py = pybind11;

template <typename T>
class OptionsBinder {
 public:
  OptionsBinder(py::module_& m, const char* name, const char* doc) : cls_(m, name, doc), name_(name) {}

  // A field reached through accessor(T&) -> V&. Taken as a std::function so that the lambdas below, and
  // the pybind11 wrappers made of them, are one type per (T, V) and not one per field (about 50 fields):
  // the bindings' compile and LTO link took 56.6 s CPU instead of 61.5 s, the module 7% smaller.
  template <typename V>
  OptionsBinder& field(const char* name, std::function<V&(T&)> access) {
    const std::string key = name;
    fields_->order.push_back(key);
    fields_->set[key] = [access, key](T& o, const py::handle& value) {
      try {
        access(o) = value.cast<V>();
      } catch (const py::cast_error&) {
        throw py::type_error(key + ": wrong type " + py::str(py::type::of(value)).template cast<std::string>());
      }
    };
    fields_->get[key] = [access](const T& o) { return py::cast(access(const_cast<T&>(o))); };
    cls_.def_property_readonly(name, [access](const T& o) { return access(const_cast<T&>(o)); });
    return *this;
  }

  // A field with explicit conversions (e.g. an enum shown as a string).
  OptionsBinder& custom(const char* name, std::function<void(T&, const py::handle&)> set,
                        std::function<py::object(const T&)> get) {
    const std::string key = name;
    fields_->order.push_back(key);
    fields_->set[key] = set;
    fields_->get[key] = get;
    cls_.def_property_readonly(name, get);
    return *this;
  }

  template <typename Validate>
  void finish(Validate validate) {
    auto fields = fields_;
    const std::string cls_name = name_;
    cls_.def(py::init([fields, cls_name, validate](const py::kwargs& kw) {
      T o;
      for (const auto& item : kw) {
        const std::string key = py::str(item.first);
        const auto it = fields->set.find(key);
        if (it == fields->set.end()) throw py::type_error(cls_name + ": unknown option '" + key + "'");
        it->second(o, item.second);
      }
      validate(o);
      return o;
    }));
    cls_.def("__repr__", [fields, cls_name](const T& o) {
      std::ostringstream s;
      s << cls_name << "(";
      for (std::size_t i = 0; i < fields->order.size(); ++i)
        s << (i ? ", " : "") << fields->order[i] << "=" << py::repr(fields->get.at(fields->order[i])(o)).template cast<std::string>();
      s << ")";
      return s.str();
    });
    cls_.def("to_dict", [fields](const T& o) {
      py::dict d;
      for (const auto& k : fields->order) d[py::str(k)] = fields->get.at(k)(o);
      return d;
    }, "the options as a dict (keyword arguments that rebuild them)");
    cls_.def(py::pickle([fields](const T& o) {
      py::dict d;
      for (const auto& k : fields->order) d[py::str(k)] = fields->get.at(k)(o);
      return d;
    }, [fields, validate](const py::dict& d) {
      T o;
      for (const auto& item : d) fields->set.at(py::str(item.first))(o, item.second);
      validate(o);
      return o;
    }));
  }

  py::class_<T>& cls() { return cls_; }

 private:
  struct Fields {
    std::vector<std::string> order;
    std::map<std::string, std::function<void(T&, const py::handle&)>> set;
    std::map<std::string, std::function<py::object(const T&)>> get;
  };
  py::class_<T> cls_;
  std::string name_;
  std::shared_ptr<Fields> fields_ = std::make_shared<Fields>();
};

}  // namespace swarmtrack::bindings
