#include "rotorsens/allocator_tuning.hpp"

#include <cstdlib>  // defines __GLIBC__ on glibc systems (checked below)

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace rotorsens {

void retainFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
}

}  // namespace rotorsens
