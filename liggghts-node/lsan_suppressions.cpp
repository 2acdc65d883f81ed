// LeakSanitizer's suppressions for the programs that load LIGGGHTS and OpenMPI (liggghts-node and
// its tests, under the asan preset): both libraries keep allocations until exit by design (MPI's
// and LIGGGHTS' static tables). Leaks in granair's own code are still reported. The sanitizer
// runtime calls these functions when it is linked in; otherwise they are never used.
//
// Full stacks at malloc (fast_unwind_on_malloc=0; ASAN_OPTIONS set in the environment still
// apply on top): OpenMPI's plugins are unloaded before the leak check, so a short stack of a
// plugin's allocation names no module; the whole stack reaches libmpi, which the list names.
extern "C" const char* __asan_default_options();  // NOLINT: the sanitizer's name
extern "C" const char* __asan_default_options() {
    return "fast_unwind_on_malloc=0";
}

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
