// Transparent huge pages for a whole process's heap, where the kernel only gives them on
// request (THP "madvise" mode, the default of many distributions).
#pragma once

namespace vbnoise {

/// Call first thing in main(), before any input is read or thread started. Where glibc is
/// 2.35 or newer and neither VBNOISE_HUGE_PAGES=0 nor a glibc.malloc.hugetlb tunable is set,
/// the process restarts itself (execv of /proc/self/exe, same pid, argv, descriptors and
/// environment) with glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES, so that malloc advises
/// the kernel to back its heap with 2 MiB pages. The first touch of each 4 KiB page is costly
/// (on the bunny, a tenth of the run, docs/performance.md). Returns only when it did not
/// restart: elsewhere, when turned off, or when the restart failed (the process goes on).
void restart_with_huge_pages(char** argv);

}  // namespace vbnoise
