#pragma once
// The FMI 2.0 C interface (co-simulation), declared by us from the standard's text (FMI 2.0.x,
// chapters 2.1 and 4): its type names, the status and kind enumerations with their values, the
// callback structure, and the functions' names, argument types and order. Both the FMU's binary
// (fmu/cats_fmu.cpp, which defines the functions) and the test importer (tests/fmu_importer.hpp,
// which looks them up with dlsym) use this one header.
#include <cstddef>

extern "C" {

using fmi2Component = void*;
using fmi2ComponentEnvironment = void*;
using fmi2FMUstate = void*;
using fmi2ValueReference = unsigned int;
using fmi2Real = double;
using fmi2Integer = int;
using fmi2Boolean = int;
using fmi2Char = char;
using fmi2String = const fmi2Char*;
using fmi2Byte = char;

inline constexpr fmi2Boolean fmi2True = 1;
inline constexpr fmi2Boolean fmi2False = 0;

enum fmi2Status { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending };
enum fmi2Type { fmi2ModelExchange, fmi2CoSimulation };
enum fmi2StatusKind { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated };

using fmi2CallbackLogger = void (*)(fmi2ComponentEnvironment, fmi2String instance_name, fmi2Status, fmi2String category,
                                    fmi2String message, ...);
using fmi2CallbackAllocateMemory = void* (*)(std::size_t count, std::size_t size);
using fmi2CallbackFreeMemory = void (*)(void*);
using fmi2StepFinished = void (*)(fmi2ComponentEnvironment, fmi2Status);

struct fmi2CallbackFunctions {
  fmi2CallbackLogger logger;
  fmi2CallbackAllocateMemory allocateMemory;
  fmi2CallbackFreeMemory freeMemory;
  fmi2StepFinished stepFinished;
  fmi2ComponentEnvironment componentEnvironment;
};

// The functions, as pointer types (an importer's dlsym) and, in the binary, as exported definitions.
using fmi2GetTypesPlatformTYPE = const char* (*)();
using fmi2GetVersionTYPE = const char* (*)();
using fmi2SetDebugLoggingTYPE = fmi2Status (*)(fmi2Component, fmi2Boolean logging_on, std::size_t n_categories,
                                               const fmi2String categories[]);
using fmi2InstantiateTYPE = fmi2Component (*)(fmi2String instance_name, fmi2Type, fmi2String guid,
                                              fmi2String resource_location, const fmi2CallbackFunctions*,
                                              fmi2Boolean visible, fmi2Boolean logging_on);
using fmi2FreeInstanceTYPE = void (*)(fmi2Component);
using fmi2SetupExperimentTYPE = fmi2Status (*)(fmi2Component, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                                               fmi2Real start_time, fmi2Boolean stop_time_defined, fmi2Real stop_time);
using fmi2EnterInitializationModeTYPE = fmi2Status (*)(fmi2Component);
using fmi2ExitInitializationModeTYPE = fmi2Status (*)(fmi2Component);
using fmi2TerminateTYPE = fmi2Status (*)(fmi2Component);
using fmi2ResetTYPE = fmi2Status (*)(fmi2Component);
using fmi2GetRealTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Real[]);
using fmi2GetIntegerTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Integer[]);
using fmi2GetBooleanTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Boolean[]);
using fmi2GetStringTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2String[]);
using fmi2SetRealTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, const fmi2Real[]);
using fmi2SetIntegerTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, const fmi2Integer[]);
using fmi2SetBooleanTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, const fmi2Boolean[]);
using fmi2SetStringTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, const fmi2String[]);
using fmi2GetFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate*);
using fmi2SetFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate);
using fmi2FreeFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate*);
using fmi2SerializedFMUstateSizeTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate, std::size_t*);
using fmi2SerializeFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate, fmi2Byte[], std::size_t);
using fmi2DeSerializeFMUstateTYPE = fmi2Status (*)(fmi2Component, const fmi2Byte[], std::size_t, fmi2FMUstate*);
using fmi2GetDirectionalDerivativeTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference unknown[], std::size_t,
                                                        const fmi2ValueReference known[], std::size_t,
                                                        const fmi2Real dv_known[], fmi2Real dv_unknown[]);
using fmi2SetRealInputDerivativesTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t,
                                                       const fmi2Integer order[], const fmi2Real[]);
using fmi2GetRealOutputDerivativesTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t,
                                                        const fmi2Integer order[], fmi2Real[]);
using fmi2DoStepTYPE = fmi2Status (*)(fmi2Component, fmi2Real current_communication_point,
                                      fmi2Real communication_step_size, fmi2Boolean no_set_fmu_state_prior);
using fmi2CancelStepTYPE = fmi2Status (*)(fmi2Component);
using fmi2GetStatusTYPE = fmi2Status (*)(fmi2Component, const fmi2StatusKind, fmi2Status*);
using fmi2GetRealStatusTYPE = fmi2Status (*)(fmi2Component, const fmi2StatusKind, fmi2Real*);
using fmi2GetIntegerStatusTYPE = fmi2Status (*)(fmi2Component, const fmi2StatusKind, fmi2Integer*);
using fmi2GetBooleanStatusTYPE = fmi2Status (*)(fmi2Component, const fmi2StatusKind, fmi2Boolean*);
using fmi2GetStringStatusTYPE = fmi2Status (*)(fmi2Component, const fmi2StatusKind, fmi2String*);

}  // extern "C"
