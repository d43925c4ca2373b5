// The source commit this library was built from, for the results' provenance. Kept in a
// translation unit of its own: cmake/git_commit.cmake rewrites the generated header after each
// commit, and only this file then recompiles.
#if __has_include("ararat_git_commit.h")
#include "ararat_git_commit.h"  // generated at build time (cmake/git_commit.cmake)
#endif
#ifndef ARARAT_GIT_COMMIT
#define ARARAT_GIT_COMMIT ""
#endif

namespace ararat::io {
/// `git describe --always --dirty` of the source tree at build time ("" outside a checkout).
const char* build_commit() { return ARARAT_GIT_COMMIT; }
}  // namespace ararat::io
