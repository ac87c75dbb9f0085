#!/usr/bin/env bash
# The recording and the live view checked by independent protocol peers from npm (pinned in
# package-lock.json): @mcap/core reads run.mcap, @foxglove/ws-protocol subscribes to --live.
# usage: run-peers.sh TRACKPICK_BINARY WORK_DIR
set -euo pipefail
trackpick=$1
work=$2
cd "$(dirname "$0")"
npm ci --no-audit --no-fund --loglevel=error
rm -rf "$work"
mkdir -p "$work"
TRACKPICK="$trackpick" WORK="$work" node --test peers.test.mjs
