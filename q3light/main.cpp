// q3light: `q3light [-light] [options] maps/foo.map` lights a map; `q3light info` and `q3light diff` are
// the inspection tools; `q3light options` lists the option table.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>

#include "q3light/compile.h"
#include "q3light/heap.h"
#include "q3light/info.h"
#ifdef Q3LIGHT_HAVE_DIFF
#include "q3light/diff/diff_cli.h"
#endif

int main(int argc, char** argv) {
    // Past a file-size limit (ulimit -f) write(2) then fails with EFBIG, which the atomic writer reports
    // and cleans up after, instead of the default SIGXFSZ killing the process mid-write.
    std::signal(SIGXFSZ, SIG_IGN);
    q3l::prepareHeap();
    try {
        if (argc >= 2 && std::strcmp(argv[1], "info") == 0) return q3l::runInfo(argc - 1, argv + 1);
        if (argc >= 2 && std::strcmp(argv[1], "options") == 0) return q3l::runOptions(argc - 1, argv + 1);
#ifdef Q3LIGHT_HAVE_DIFF
        if (argc >= 2 && std::strcmp(argv[1], "diff") == 0) return q3l::diff::runDiff(argc - 1, argv + 1);
        if (argc >= 2 && std::strcmp(argv[1], "fingerprint") == 0)
            return q3l::diff::runFingerprint(argc - 1, argv + 1);
#endif
        return q3l::runLight(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
}
