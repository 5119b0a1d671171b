#pragma once
// Internal: RAII owners for the SUNDIALS C handles and the one place where CVODES return codes
// become exceptions. Used by the transition-matrix integrator and the trim's shooting integrator.

#include <cstdlib>
#include <sstream>
#include <string>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "rotorsens/types.hpp"
#include "serial_vector_kernels.hpp"

namespace rotorsens::cvodes {

struct ContextOwner {
  SUNContext ctx = nullptr;
  ContextOwner() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw IntegrationError("SUNContext_Create failed");
  }
  ~ContextOwner() { SUNContext_Free(&ctx); }
};
struct VectorOwner {
  N_Vector v = nullptr;
  VectorOwner(sunindextype n, SUNContext ctx) : v(N_VNew_Serial(n, ctx)) {
    if (!v) throw IntegrationError("N_VNew_Serial failed");
    useOptimizedKernels(v);
  }
  ~VectorOwner() { N_VDestroy(v); }
};
struct VectorArrayOwner {
  N_Vector* v = nullptr;
  int count = 0;
  VectorArrayOwner(int c, N_Vector like) : v(N_VCloneVectorArray(c, like)), count(c) {}
  ~VectorArrayOwner() {
    if (v) N_VDestroyVectorArray(v, count);
  }
};
// CVODES failures reach the user through IntegrationError (with the flag name), not stderr.
inline void silentErrorHandler(int, const char*, const char*, char*, void*) {}

struct CvodeOwner {
  void* mem = nullptr;
  explicit CvodeOwner(int method, SUNContext ctx) : mem(CVodeCreate(method, ctx)) {
    if (!mem) throw IntegrationError("CVodeCreate failed");
    CVodeSetErrHandlerFn(mem, silentErrorHandler, nullptr);
  }
  ~CvodeOwner() { CVodeFree(&mem); }
};
struct SolverOwner {
  SUNNonlinearSolver nls = nullptr;
  ~SolverOwner() {
    if (nls) SUNNonlinSolFree(nls);
  }
};
struct LinearOwner {
  SUNMatrix J = nullptr;
  SUNLinearSolver ls = nullptr;
  ~LinearOwner() {
    if (ls) SUNLinSolFree(ls);
    if (J) SUNMatDestroy(J);
  }
};

// One boundary where CVODES return codes become exceptions.
// CVodeGetReturnFlagName returns a malloc'd string that the caller owns (found by LeakSanitizer).
inline std::string flagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string copy = name ? name : "unknown CVODES flag";
  std::free(name);
  return copy;
}

inline void check(int flag, const char* call) {
  if (flag < 0) {
    std::ostringstream out;
    out << call << " failed: " << flagName(flag);
    throw IntegrationError(out.str());
  }
}


}  // namespace rotorsens::cvodes
