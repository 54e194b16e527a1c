#!/bin/sh
# The image's binary without its line tables, and the line tables in a file of their own:
#
#   docker/split-debug.sh BINARY OUTDIR      -> OUTDIR/graspd (for the image), OUTDIR/graspd.debug
#
# The release profile keeps line tables (Cargo.toml: debug = "line-tables-only"), which is 55 of the
# binary's 69 MB. OUTDIR/graspd keeps its symbol table (2 MB: a panic's backtrace still names the
# functions) and a .gnu_debuglink to graspd.debug, so gdb, addr2line -e graspd.debug or
# `eu-stack --debuginfo-path` find the lines again. The Dockerfile runs this in its build stage,
# and docker/ci.sh on CI's release build: both images get the same stripping.
set -eu
if [ "$#" -ne 2 ]; then
  echo "usage: $0 BINARY OUTDIR" >&2
  exit 2
fi
binary=$1
out=$2
mkdir -p "$out"
objcopy --only-keep-debug "$binary" "$out/graspd.debug"
chmod 0644 "$out/graspd.debug"
objcopy --strip-debug "$binary" "$out/graspd.tmp"
# The debug link names the file (no directory) and records its CRC: run from OUTDIR.
(cd "$out" && objcopy --add-gnu-debuglink=graspd.debug graspd.tmp graspd && rm graspd.tmp)
chmod 0755 "$out/graspd"
