#include "lfd/realtime.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>

namespace lfd {

bool keep_heap_resident() {
  // 256 MiB: far above any matrix of the core, far below the machine's memory.
  const bool a = mallopt(M_MMAP_THRESHOLD, 256 << 20) == 1;
  const bool b = mallopt(M_TRIM_THRESHOLD, 512 << 20) == 1;
  return a && b;
}

void release_free_memory() { malloc_trim(0); }

bool make_this_thread_realtime(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

}  // namespace lfd
