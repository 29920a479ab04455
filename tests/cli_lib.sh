# Sourced by the CLI case scripts. expect_exit CODE COMMAND...: runs COMMAND and fails the case
# unless it exits with exactly CODE (0 success, 2 bad input, 1 an internal failure). Its stderr
# is kept in err.txt for the case to read, and shown when the code is wrong.
expect_exit() {
  local want=$1 got
  shift
  set +e
  "$@" 2>err.txt
  got=$?
  set -e
  if [ "$got" -ne "$want" ]; then
    echo "expected exit $want, got $got: $*" >&2
    cat err.txt >&2
    exit 1
  fi
}

# says WORDS: fails the case unless the last expect_exit's stderr contains WORDS.
says() {
  grep -qF -- "$1" err.txt || { echo "stderr lacks '$1':" >&2; cat err.txt >&2; exit 1; }
}

# `command | contains PATTERN`: like grep -q, but reads all of its input first, so the command never
# dies of SIGPIPE (which pipefail would report as a failure) when the match comes early.
contains() {
  local all
  all=$(cat)
  grep -q -- "$1" <<<"$all"
}
