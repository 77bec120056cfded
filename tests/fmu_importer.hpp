#pragma once
// A test-only FMI 2.0 co-simulation importer: unzips an FMU (Debian's minizip), reads its
// modelDescription.xml (libxml2), loads binaries/linux64/<modelIdentifier>.so with dlopen and
// drives instances through the functions of fmu/fmi2.hpp. Just what tests/test_fmu.cpp needs.
#include <dlfcn.h>
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <unzip.h>

#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "../fmu/fmi2.hpp"

namespace cats::test::fmi {

// Extracts every entry of zip into dir; refuses absolute names and "..".
inline std::vector<std::string> unzip_to(const std::filesystem::path& zip, const std::filesystem::path& dir) {
  unzFile z = unzOpen64(zip.c_str());
  if (z == nullptr) throw std::runtime_error("cannot open zip " + zip.string());
  std::vector<std::string> names;
  for (int rc = unzGoToFirstFile(z); rc == UNZ_OK; rc = unzGoToNextFile(z)) {
    char name[1024];
    unz_file_info64 info{};
    if (unzGetCurrentFileInfo64(z, &info, name, sizeof name, nullptr, 0, nullptr, 0) != UNZ_OK) break;
    const std::string n(name);
    if (n.empty() || n.front() == '/' || n.find("..") != std::string::npos) throw std::runtime_error("bad zip entry " + n);
    names.push_back(n);
    if (n.back() == '/') continue;
    const std::filesystem::path out = dir / n;
    std::filesystem::create_directories(out.parent_path());
    if (unzOpenCurrentFile(z) != UNZ_OK) throw std::runtime_error("cannot open entry " + n);
    std::ofstream f(out, std::ios::binary);
    char buf[65536];
    for (int got = unzReadCurrentFile(z, buf, sizeof buf); got != 0; got = unzReadCurrentFile(z, buf, sizeof buf)) {
      if (got < 0) throw std::runtime_error("cannot read entry " + n);
      f.write(buf, got);
    }
    unzCloseCurrentFile(z);
  }
  unzClose(z);
  return names;
}

struct ScalarVariable {
  std::string name;
  unsigned vr = 0;
  std::string causality = "local";      // the schema's defaults
  std::string variability = "continuous";
  std::string initial;
  std::string type;  // Real, Boolean, ...
  std::optional<std::string> start;
  std::string unit;
  std::optional<std::string> min, max;
};

struct ModelDescription {
  std::map<std::string, std::string> root;        // fmiModelDescription's attributes
  std::map<std::string, std::string> cosim;       // CoSimulation's attributes
  std::map<std::string, std::string> experiment;  // DefaultExperiment's attributes
  std::vector<std::string> elements;              // the root's child elements, in order
  std::vector<std::string> units;                 // UnitDefinitions
  std::vector<ScalarVariable> variables;          // in document order (index = position + 1)
  std::vector<int> outputs, initial_unknowns;     // ModelStructure's Unknown indices
  std::map<int, std::string> output_dependencies;

  [[nodiscard]] const ScalarVariable& var(const std::string& name) const {
    for (const auto& v : variables) {
      if (v.name == name) return v;
    }
    throw std::out_of_range("no variable " + name);
  }
  [[nodiscard]] bool has(const std::string& name) const {
    for (const auto& v : variables) {
      if (v.name == name) return true;
    }
    return false;
  }
  [[nodiscard]] unsigned vr(const std::string& name) const { return var(name).vr; }
};

inline std::map<std::string, std::string> attributes(xmlNode* n) {
  std::map<std::string, std::string> a;
  for (xmlAttr* at = n->properties; at != nullptr; at = at->next) {
    xmlChar* v = xmlNodeListGetString(n->doc, at->children, 1);
    a[reinterpret_cast<const char*>(at->name)] = v != nullptr ? reinterpret_cast<const char*>(v) : "";
    xmlFree(v);
  }
  return a;
}

inline std::vector<xmlNode*> children(xmlNode* n) {
  std::vector<xmlNode*> out;
  for (xmlNode* c = n->children; c != nullptr; c = c->next) {
    if (c->type == XML_ELEMENT_NODE) out.push_back(c);
  }
  return out;
}

inline std::string name_of(xmlNode* n) { return reinterpret_cast<const char*>(n->name); }

// Parses the file (a syntax error throws) into the parts the tests check.
inline ModelDescription read_model_description(const std::filesystem::path& file) {
  xmlDoc* doc = xmlReadFile(file.c_str(), nullptr, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
  if (doc == nullptr) throw std::runtime_error("modelDescription.xml is not well-formed XML");
  std::unique_ptr<xmlDoc, void (*)(xmlDoc*)> guard(doc, xmlFreeDoc);
  xmlNode* root = xmlDocGetRootElement(doc);
  if (root == nullptr || name_of(root) != "fmiModelDescription") throw std::runtime_error("root is not fmiModelDescription");
  ModelDescription md;
  md.root = attributes(root);
  for (xmlNode* c : children(root)) {
    const std::string n = name_of(c);
    md.elements.push_back(n);
    if (n == "CoSimulation") md.cosim = attributes(c);
    if (n == "DefaultExperiment") md.experiment = attributes(c);
    if (n == "UnitDefinitions") {
      for (xmlNode* u : children(c)) md.units.push_back(attributes(u)["name"]);
    }
    if (n == "ModelVariables") {
      for (xmlNode* sv : children(c)) {
        auto a = attributes(sv);
        ScalarVariable v;
        v.name = a["name"];
        v.vr = static_cast<unsigned>(std::stoul(a.at("valueReference")));
        if (a.count("causality")) v.causality = a["causality"];
        if (a.count("variability")) v.variability = a["variability"];
        if (a.count("initial")) v.initial = a["initial"];
        const auto types = children(sv);
        if (types.size() != 1) throw std::runtime_error(v.name + ": expected one type element");
        v.type = name_of(types[0]);
        auto t = attributes(types[0]);
        if (t.count("start")) v.start = t["start"];
        if (t.count("unit")) v.unit = t["unit"];
        if (t.count("min")) v.min = t["min"];
        if (t.count("max")) v.max = t["max"];
        md.variables.push_back(v);
      }
    }
    if (n == "ModelStructure") {
      for (xmlNode* part : children(c)) {
        for (xmlNode* u : children(part)) {
          auto a = attributes(u);
          const int index = std::stoi(a.at("index"));
          if (name_of(part) == "Outputs") {
            md.outputs.push_back(index);
            if (a.count("dependencies")) md.output_dependencies[index] = a["dependencies"];
          }
          if (name_of(part) == "InitialUnknowns") md.initial_unknowns.push_back(index);
        }
      }
    }
  }
  return md;
}

// The FMI functions of one loaded binary.
struct Api {
  void* handle = nullptr;
  fmi2GetVersionTYPE get_version;
  fmi2GetTypesPlatformTYPE get_types_platform;
  fmi2InstantiateTYPE instantiate;
  fmi2FreeInstanceTYPE free_instance;
  fmi2SetupExperimentTYPE setup_experiment;
  fmi2EnterInitializationModeTYPE enter_initialization_mode;
  fmi2ExitInitializationModeTYPE exit_initialization_mode;
  fmi2TerminateTYPE terminate;
  fmi2ResetTYPE reset;
  fmi2GetRealTYPE get_real;
  fmi2SetRealTYPE set_real;
  fmi2GetBooleanTYPE get_boolean;
  fmi2SetBooleanTYPE set_boolean;
  fmi2DoStepTYPE do_step;
  fmi2GetRealStatusTYPE get_real_status;
  fmi2GetBooleanStatusTYPE get_boolean_status;
  fmi2GetFMUstateTYPE get_fmu_state;

  explicit Api(const std::filesystem::path& so) {
    handle = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) throw std::runtime_error(std::string("dlopen: ") + dlerror());
    get_version = sym<fmi2GetVersionTYPE>("fmi2GetVersion");
    get_types_platform = sym<fmi2GetTypesPlatformTYPE>("fmi2GetTypesPlatform");
    instantiate = sym<fmi2InstantiateTYPE>("fmi2Instantiate");
    free_instance = sym<fmi2FreeInstanceTYPE>("fmi2FreeInstance");
    setup_experiment = sym<fmi2SetupExperimentTYPE>("fmi2SetupExperiment");
    enter_initialization_mode = sym<fmi2EnterInitializationModeTYPE>("fmi2EnterInitializationMode");
    exit_initialization_mode = sym<fmi2ExitInitializationModeTYPE>("fmi2ExitInitializationMode");
    terminate = sym<fmi2TerminateTYPE>("fmi2Terminate");
    reset = sym<fmi2ResetTYPE>("fmi2Reset");
    get_real = sym<fmi2GetRealTYPE>("fmi2GetReal");
    set_real = sym<fmi2SetRealTYPE>("fmi2SetReal");
    get_boolean = sym<fmi2GetBooleanTYPE>("fmi2GetBoolean");
    set_boolean = sym<fmi2SetBooleanTYPE>("fmi2SetBoolean");
    do_step = sym<fmi2DoStepTYPE>("fmi2DoStep");
    get_real_status = sym<fmi2GetRealStatusTYPE>("fmi2GetRealStatus");
    get_boolean_status = sym<fmi2GetBooleanStatusTYPE>("fmi2GetBooleanStatus");
    get_fmu_state = sym<fmi2GetFMUstateTYPE>("fmi2GetFMUstate");
    // Every other function of the standard's co-simulation interface must be there too.
    for (const char* f : {"fmi2SetDebugLogging", "fmi2GetInteger", "fmi2SetInteger", "fmi2GetString", "fmi2SetString",
                          "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
                          "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
                          "fmi2GetRealOutputDerivatives", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetIntegerStatus",
                          "fmi2GetStringStatus"}) {
      (void)sym<void*>(f);
    }
  }
  ~Api() {
    if (handle != nullptr) dlclose(handle);
  }
  Api(const Api&) = delete;
  Api& operator=(const Api&) = delete;

  template <class F>
  F sym(const char* name) {
    void* p = dlsym(handle, name);
    if (p == nullptr) throw std::runtime_error(std::string("missing symbol ") + name);
    return reinterpret_cast<F>(p);
  }
};

// What the logger received, per instance (its componentEnvironment).
struct Log {
  std::vector<std::pair<fmi2Status, std::string>> messages;
  [[nodiscard]] std::string all() const {
    std::string s;
    for (const auto& [status, text] : messages) s += text + "\n";
    return s;
  }
};

extern "C" inline void test_logger(fmi2ComponentEnvironment env, fmi2String, fmi2Status status, fmi2String, fmi2String message, ...) {
  char buf[4096];
  va_list args;
  va_start(args, message);
  std::vsnprintf(buf, sizeof buf, message, args);
  va_end(args);
  static_cast<Log*>(env)->messages.emplace_back(status, buf);
}

// An unpacked FMU with its binary loaded.
struct Fmu {
  std::filesystem::path dir;
  ModelDescription md;
  std::unique_ptr<Api> api;

  Fmu(const std::filesystem::path& fmu_file, const std::filesystem::path& into) : dir(into) {
    unzip_to(fmu_file, dir);
    md = read_model_description(dir / "modelDescription.xml");
    api = std::make_unique<Api>(binary());
  }
  [[nodiscard]] std::filesystem::path binary() const {
    return dir / "binaries" / "linux64" / (md.cosim.at("modelIdentifier") + ".so");
  }
  [[nodiscard]] std::string resource_uri() const { return "file://" + (dir / "resources").string(); }
};

// One instance, freed on destruction.
class Instance {
 public:
  Instance(const Fmu& fmu, const std::string& name, const std::string& guid_override = {})
      : fmu_(fmu), log_(std::make_unique<Log>()) {
    callbacks_ = {test_logger, nullptr, nullptr, nullptr, log_.get()};
    const std::string guid = guid_override.empty() ? fmu.md.root.at("guid") : guid_override;
    c_ = fmu.api->instantiate(name.c_str(), fmi2CoSimulation, guid.c_str(), fmu.resource_uri().c_str(), &callbacks_, fmi2False,
                              fmi2False);
  }
  ~Instance() {
    if (c_ != nullptr) fmu_.api->free_instance(c_);
  }
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  [[nodiscard]] fmi2Component get() const { return c_; }
  [[nodiscard]] const Log& log() const { return *log_; }
  [[nodiscard]] const Api& api() const { return *fmu_.api; }

  fmi2Status set(const std::string& name, double v) {
    const fmi2ValueReference vr = fmu_.md.vr(name);
    return fmu_.api->set_real(c_, &vr, 1, &v);
  }
  [[nodiscard]] double get(const std::string& name) const {
    const fmi2ValueReference vr = fmu_.md.vr(name);
    double v = 0.0;
    if (fmu_.api->get_real(c_, &vr, 1, &v) != fmi2OK) throw std::runtime_error("fmi2GetReal " + name + ": " + log_->all());
    return v;
  }
  // setupExperiment(0), enter and exit initialisation; throws on a status other than OK.
  void initialise() {
    if (fmu_.api->setup_experiment(c_, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
        fmu_.api->enter_initialization_mode(c_) != fmi2OK || fmu_.api->exit_initialization_mode(c_) != fmi2OK) {
      throw std::runtime_error("initialisation failed: " + log_->all());
    }
  }
  fmi2Status step(double t, double h) { return fmu_.api->do_step(c_, t, h, fmi2True); }

 private:
  const Fmu& fmu_;
  std::unique_ptr<Log> log_;
  fmi2CallbackFunctions callbacks_{};
  fmi2Component c_ = nullptr;
};

}  // namespace cats::test::fmi
