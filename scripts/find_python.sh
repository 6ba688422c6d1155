#!/usr/bin/env bash
# Prints the path of a CPython 3.12 interpreter, or fails with a one-line message.
# Order: $PYTHON, then python3.12 on PATH, then pyenv's versions folder.
set -u
is312() { "$1" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 12) else 1)' >/dev/null 2>&1; }
if [ -n "${PYTHON:-}" ]; then
  if is312 "$PYTHON"; then echo "$PYTHON"; exit 0; fi
  echo "error: PYTHON=$PYTHON is not a working Python 3.12 interpreter" >&2; exit 1
fi
if command -v python3.12 >/dev/null 2>&1 && is312 python3.12; then command -v python3.12; exit 0; fi
for root in "${PYENV_ROOT:-}" "$HOME/.pyenv" /root/.pyenv; do
  [ -n "$root" ] || continue
  for cand in "$root"/versions/3.12*/bin/python3.12; do
    if [ -x "$cand" ] && is312 "$cand"; then echo "$cand"; exit 0; fi
  done
done
echo "error: no Python 3.12 found; install one or run 'make PYTHON=/path/to/python3.12 ...'" >&2
exit 1
