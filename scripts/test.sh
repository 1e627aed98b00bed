#!/usr/bin/env bash
# The test command. Sets up what the tests need, builds in release (the physics tests need
# the speed), builds the `ricochet` binary the end-to-end tests drive (with the workspace's
# feature set, so no dependency is built twice), and runs every test of the workspace.
#
# Set-up, each step saying what it did:
# - PostgreSQL for the scale-out store tests: RICOCHET_TEST_POSTGRES_URL if set; else a server
#   already answering at 127.0.0.1:5432 (database `test`, trust auth); else the local
#   cluster started with pg_ctlcluster; else a throwaway cluster (initdb + pg_ctl in a temp
#   dir, stopped and removed on exit).
# - Chromium for the headless-browser test of the HTML pages: `chromium` or
#   `chromium-browser` on PATH; else, as root with apt-get, Debian's package is installed
#   (RICOCHET_NO_INSTALL=1 to never install).
#
# Without one of them the other tests still run and the end says which tests did not run and
# how to get them. Under CI=true a missing part is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."

ci=false
[[ "${CI:-}" == "true" ]] && ci=true
skipped=()   # "what did not run: how to get it"
skip_args=() # libtest filters for the tests that cannot run

say() { echo "test.sh: $*" >&2; }

# --- PostgreSQL -----------------------------------------------------------------------------
pg_bin() {
  # The PostgreSQL program $1: on PATH, else in Debian's versioned directory.
  if command -v "$1" >/dev/null 2>&1; then
    command -v "$1"
  else
    ls -1d /usr/lib/postgresql/*/bin/"$1" 2>/dev/null | sort -V | tail -n1
  fi
}

pg_answers() {
  local isready
  isready="$(pg_bin pg_isready)"
  [[ -n "$isready" ]] && "$isready" -q -d "$1" >/dev/null 2>&1
}

throwaway_cluster() {
  # A cluster of its own in a temp dir on a random free port; sets PG_URL.
  local initdb pg_ctl createdb dir port run=()
  initdb="$(pg_bin initdb)" pg_ctl="$(pg_bin pg_ctl)" createdb="$(pg_bin createdb)"
  [[ -n "$initdb" && -n "$pg_ctl" && -n "$createdb" ]] || return 1
  dir="$(mktemp -d "${TMPDIR:-/tmp}/ricochet-pg.XXXXXX")"
  if [[ "$(id -u)" == 0 ]]; then
    # PostgreSQL refuses to run as root: run it as the `postgres` user if there is one.
    id postgres >/dev/null 2>&1 || return 1
    chown postgres "$dir"
    run=(runuser -u postgres --)
  fi
  port=$((20000 + RANDOM % 20000))
  while pg_answers "postgres://127.0.0.1:$port/postgres"; do port=$((port + 1)); done
  "${run[@]}" "$initdb" -D "$dir/data" -U postgres -A trust >"$dir/initdb.log" 2>&1 || return 1
  "${run[@]}" "$pg_ctl" -D "$dir/data" -l "$dir/server.log" -w \
    -o "-p $port -k $dir -c listen_addresses=127.0.0.1" start >/dev/null || return 1
  PG_THROWAWAY=("${run[@]}" "$pg_ctl" -D "$dir/data" -m fast stop)
  PG_THROWAWAY_DIR="$dir"
  "${run[@]}" "$createdb" -h 127.0.0.1 -p "$port" -U postgres test || return 1
  PG_URL="postgres://postgres@127.0.0.1:$port/test"
}

cleanup() {
  if [[ -n "${PG_THROWAWAY_DIR:-}" ]]; then
    "${PG_THROWAWAY[@]}" >/dev/null 2>&1 || true
    rm -rf "$PG_THROWAWAY_DIR"
  fi
}
trap cleanup EXIT

default_url="postgres://postgres@127.0.0.1:5432/test"
if [[ -n "${RICOCHET_TEST_POSTGRES_URL:-}" ]]; then
  say "PostgreSQL: $RICOCHET_TEST_POSTGRES_URL (from RICOCHET_TEST_POSTGRES_URL)"
elif pg_answers "$default_url"; then
  export RICOCHET_TEST_POSTGRES_URL="$default_url"
  say "PostgreSQL: the server at $default_url"
else
  if command -v pg_ctlcluster >/dev/null 2>&1 && [[ -d /etc/postgresql ]]; then
    version="$(ls /etc/postgresql | sort -V | tail -n1)"
    pg_ctlcluster --skip-systemctl-redirect "$version" main start >/dev/null 2>&1 || true
  fi
  if pg_answers "$default_url"; then
    export RICOCHET_TEST_POSTGRES_URL="$default_url"
    say "PostgreSQL: started the local cluster, $default_url"
  elif throwaway_cluster; then
    export RICOCHET_TEST_POSTGRES_URL="$PG_URL"
    say "PostgreSQL: a throwaway cluster in $PG_THROWAWAY_DIR, $PG_URL"
  else
    $ci && { say "CI=true and no PostgreSQL server could be reached or started"; exit 1; }
    skipped+=("the PostgreSQL store and queue tests (names containing 'postgres', store::any): install PostgreSQL (e.g. apt-get install postgresql) or set RICOCHET_TEST_POSTGRES_URL")
    skip_args+=(--skip postgres --skip store::any::)
  fi
fi

# --- Chromium -------------------------------------------------------------------------------
find_chromium() { command -v chromium || command -v chromium-browser; }
if ! find_chromium >/dev/null 2>&1 && [[ -z "${RICOCHET_NO_INSTALL:-}" && "$(id -u)" == 0 ]] \
  && command -v apt-get >/dev/null 2>&1; then
  say "Chromium: installing Debian's chromium package for the browser test (RICOCHET_NO_INSTALL=1 to skip)"
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
    || say "Chromium: the install failed"
fi
if browser="$(find_chromium 2>/dev/null)"; then
  say "Chromium: $browser"
else
  $ci && { say "CI=true and Chromium is not installed (apt-get install chromium)"; exit 1; }
  skipped+=("the headless-browser test of the HTML pages (service_browser): install chromium (e.g. apt-get install chromium)")
  skip_args+=(--skip headless_browser)
fi

# --- Build and test -------------------------------------------------------------------------
cargo build --release --workspace --bins
export RICOCHET_BIN="${RICOCHET_BIN:-${CARGO_TARGET_DIR:-$PWD/target}/release/ricochet}"
cargo test --workspace --release -- "${skip_args[@]}"

if ((${#skipped[@]})); then
  say "every other test passed; these did not run on this machine:"
  for s in "${skipped[@]}"; do say "  - $s"; done
fi
