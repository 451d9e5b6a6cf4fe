#include "lfd/realtime.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace lfd {

bool keep_heap_resident() {
  // Blocks up to 256 MiB from the heap: far above any matrix of the core, far below the machine's memory.
  const bool a = mallopt(M_MMAP_THRESHOLD, 256 << 20) == 1;
  // A heap's free top is given back beyond 4 MiB. It also applies to the threads' own arenas, which
  // malloc_trim does not shrink: at 512 MiB the top of a dictation's arena (~500 MB of decoders, freed
  // when it ends) stayed resident, and the soak's RSS did not come back (lfd-bench-soak: 99 -> 111 MB
  // after the load; 4 MiB: 94 -> 103 MB). BM_LearnSkill is the same either way (9.43 / 9.38 ms).
  const bool b = mallopt(M_TRIM_THRESHOLD, 4 << 20) == 1;
  return a && b;
}

void release_free_memory() { malloc_trim(0); }

bool make_this_thread_realtime(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

bool set_this_thread_nice(int nice) {
  // On Linux, PRIO_PROCESS with a thread id changes that thread only (POSIX would say the process).
  return setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice) == 0;
}

}  // namespace lfd
