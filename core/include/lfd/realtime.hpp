#pragma once
// Process set-up for the control programs (server, sim, benchmarks): keep freed memory in the heap so
// that the per-tick and per-learn matrices of a few hundred kB do not go back to the kernel and fault
// in again on the next use (glibc otherwise maps blocks above 128 kB fresh each time and trims the heap).
namespace lfd {
/// Call once at start-up, before threads start. Returns false where the C library refuses.
bool keep_heap_resident();
/// Give the heap's free memory back to the system (glibc malloc_trim): after a large, rare release
/// (a recogniser of ~90 MB, a burst of connections) that keep_heap_resident would otherwise keep.
void release_free_memory();
/// Run the calling thread under SCHED_FIFO at `priority` (1..99) so that a paced control loop wakes on
/// time while other threads load every core. Returns false (and changes nothing) where not permitted
/// (no CAP_SYS_NICE, no RLIMIT_RTPRIO): the thread then keeps the normal scheduler.
bool make_this_thread_realtime(int priority);
/// Set the calling thread's nice value (Linux: per thread; 0 normal, up to 19 lowest): bulk work that
/// must yield the cores to serving and control under overload. Returns false where it could not.
bool set_this_thread_nice(int nice);
}  // namespace lfd
