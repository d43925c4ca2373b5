# Sourced by scripts/setup, scripts/test and scripts/demo (bash, set -euo pipefail). Defines
# functions and ARARAT_LIB_DIR (this file's folder, absolute); prints nothing.
# CDPATH is cleared for every cd here: with it set, cd prints the folder it went to on stdout.
ARARAT_LIB_DIR="$(CDPATH='' cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd -P)"

# ararat_root: the repository root (scripts/lib/../..), absolute.
ararat_root() { (CDPATH='' cd -- "$ARARAT_LIB_DIR/../.." && pwd -P); }

# ararat_build_dir ROOT SANITIZE(0|1): the one rule for the build folder, printed as an
# absolute path: $ARARAT_BUILD_DIR if set (a relative one is taken from the current folder),
# else ROOT/build, or ROOT/build-asan when SANITIZE is 1. Pure bash: nothing else can print
# into its output. scripts/test and scripts/demo call it themselves and pass the result to
# scripts/setup as ARARAT_BUILD_DIR, so the set-up's output is never read.
ararat_build_dir() {
  local root="$1" sanitize="$2" dir
  if [ -n "${ARARAT_BUILD_DIR:-}" ]; then
    dir="$ARARAT_BUILD_DIR"
  elif [ "$sanitize" = 1 ]; then
    dir="$root/build-asan"
  else
    dir="$root/build"
  fi
  case "$dir" in
    /*) ;;
    *) dir="$PWD/$dir" ;;
  esac
  printf '%s\n' "${dir%/}"
}

# ararat_log MESSAGE...: one line on stderr, prefixed "[setup]".
ararat_log() { printf '[setup] %s\n' "$*" >&2; }

# ararat_die MESSAGE...: ararat_log, then exit 1.
ararat_die() { ararat_log "error: $*"; exit 1; }

# ararat_step LOG LABEL COMMAND [ARGS...]: runs COMMAND with stdin from /dev/null and both
# stdout and stderr into the file LOG (overwritten). Prints "[setup] LABEL ..." on stderr when
# it starts and "[setup] LABEL ... done in N s" when it ends. If COMMAND fails: prints the
# exit status, the log's path and its last ${ARARAT_LOG_TAIL:-40} lines on stderr, then exits
# with COMMAND's status. COMMAND must be a program, not a shell function (errexit would be off
# inside a function called here).
ararat_step() {
  local log="$1" label="$2" t0=$SECONDS rc=0
  shift 2
  ararat_log "$label ..."
  "$@" </dev/null >"$log" 2>&1 || rc=$?
  if [ "$rc" -ne 0 ]; then
    ararat_log "$label ... FAILED (exit $rc) after $((SECONDS - t0)) s; last lines of $log:"
    tail -n "${ARARAT_LOG_TAIL:-40}" "$log" | sed 's/^/[setup]   | /' >&2
    exit "$rc"
  fi
  ararat_log "$label ... done in $((SECONDS - t0)) s"
}

# ararat_file_locked FILE...: true if some process holds a lock (fcntl/POSIX, as dpkg and apt
# take them, or flock) on one of the FILEs that exist. Reads /proc/locks, whose entries name a
# file as MAJOR:MINOR:INODE (major and minor in hex), so it needs no fuser (psmisc) or lsof.
ararat_file_locked() {
  local f id
  [ -r /proc/locks ] || return 1
  for f in "$@"; do
    [ -e "$f" ] || continue
    # shellcheck disable=SC2046
    id="$(printf '%02x:%02x:%s' $(stat -L -c '%Hd %Ld %i' -- "$f"))"
    grep -q " $id " /proc/locks && return 0
  done
  return 1
}
