// LeakSanitizer's suppressions for the programs that load LIGGGHTS and OpenMPI (liggghts-node and
// its tests, under the asan preset): both libraries keep allocations until exit by design (MPI's
// and LIGGGHTS' static tables). Leaks in granair's own code are still reported. The sanitizer
// runtime calls this function when it is linked in; otherwise it is never used.
extern "C" const char* __lsan_default_suppressions();  // NOLINT: the sanitizer's name
extern "C" const char* __lsan_default_suppressions() {
    return "leak:libmpi.so\n"
           "leak:libopen-pal.so\n"
           "leak:libopen-rte.so\n"
           "leak:libpmix.so\n"
           "leak:libhwloc.so\n"
           "leak:libevent\n"
           "leak:libliggghts.so\n"
           "leak:mca_\n";
}
