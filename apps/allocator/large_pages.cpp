// The allocator of srwave's executables (the CLI, the tests, the benchmarks; not the library,
// which leaves the choice to its user): jemalloc, linked in place of the C library's malloc, set
// to ask for 2 MiB pages.
//
// Why: a mesh of a million vertices lives in arrays of tens of MiB. glibc maps each large block
// afresh and the kernel faults it in one 4 KiB page at a time; on virtual machines a fault can
// cost more than filling the page (on the development VM, touching 40 MiB takes 116-160 ms in
// 4 KiB pages and 2.4-3 ms in 2 MiB pages, bench/bench_memory.cpp; `srwave decode` of a
// 632 k-vertex file went from 0.51-0.74 s to 0.28-0.34 s, docs/codec.md). jemalloc asks for
// transparent huge pages on its memory (thp:always; the kernel's "madvise" mode gives them only on
// request) and keeps freed memory for the next allocation. The same allocator serves every codec in
// a process, so the benchmarks compare srwave and Draco on equal terms.
//
// jemalloc reads this string when it starts; MALLOC_CONF in the environment adds to or
// overrides it (MALLOC_CONF=thp:default restores the kernel's choice).
extern "C" {
[[gnu::used]] const char* malloc_conf = "thp:always,metadata_thp:always";
}
