#pragma once
// Internal: the arithmetic of CVODES's serial vectors, compiled with the library's optimization.

#include <nvector/nvector_serial.h>

namespace rotorsens::cvodes {

// Replaces the operations of serial vector `v` (and of every clone CVODES makes of it) by
// optimized kernels with the same results to round-off, including the fused and vector-array
// operations that CVODES uses when a vector provides them.
void useOptimizedKernels(N_Vector v);

}  // namespace rotorsens::cvodes
