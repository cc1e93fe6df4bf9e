// The process's heap policy, set once at start-up before the first large allocation.
#pragma once

namespace q3l {

// Grows the main heap in one step and asks the kernel to back it with transparent huge pages (2 MiB),
// and keeps freed memory for reuse instead of returning it. A light run first-touches its whole working
// set (60 MiB on oacmpdm8): 15 000 page faults with 4 KiB pages, 1 000 with huge pages, which on a
// virtual machine is 0.1 s of a 1.4 s run. Linux with glibc only; elsewhere, and where THP is off or the
// allocator is not glibc's (sanitizers), it does nothing. Output never depends on it.
void prepareHeap();

} // namespace q3l
