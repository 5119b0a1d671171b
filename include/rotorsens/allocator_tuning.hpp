#pragma once
/// \file allocator_tuning.hpp
/// A process-level setting for programs built on rotorsens (the CLI, the benchmarks). Each
/// Floquet analysis allocates and frees about half a megabyte (Φ(ψ_j), U(ψ_j), V(ψ_j) at every
/// node). With glibc's defaults, memory freed at the top of the heap is returned to the kernel and
/// page-faulted back by the next analysis; on a virtual machine a page fault costs microseconds,
/// which made the modal matrices of the hover rotor-body cost 0.3 of an analysis. Programs that run
/// many analyses call this once at start-up; the library itself never changes process state.

namespace rotorsens {

/// Keeps freed memory in the process (glibc mallopt: trim threshold 256 MB, top pad 64 MB, mmap
/// threshold 32 MB). A no-op where the C library has no mallopt.
void retainFreedMemory();

}  // namespace rotorsens
