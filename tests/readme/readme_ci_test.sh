#!/usr/bin/env bash
# The README's headless-CI blocks, run exactly as written against a real `artiqn serve` on the
# port they name (8080): the passing block must exit 0, the failing one non-zero with a report
# whose rule failed. Usage: readme_ci_test.sh ARTIQN_BINARY SOURCE_DIR
set -euo pipefail
bin="$1" src="$2"
work=$(mktemp -d /tmp/artiqn-readme-ci-XXXXXX)
server_pid=""
cleanup() {
  if [[ -n "$server_pid" ]]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# The fenced sh block right after the marker line.
block() {
  awk -v marker="<!-- readme-ci:$1 -->" '
    $0 == marker { armed = 1; next }
    armed && /^```sh$/ { inside = 1; next }
    inside && /^```$/ { exit }
    inside { print }' "$src/README.md"
}
for name in pass fail; do
  block "$name" >"$work/$name.sh"
  [[ -s "$work/$name.sh" ]] || { echo "README.md has no block after <!-- readme-ci:$name -->" >&2; exit 1; }
done

if (exec 3<>/dev/tcp/127.0.0.1/8080) 2>/dev/null; then
  echo "port 8080 is in use: the README's blocks name it, so this test needs it free" >&2
  exit 1
fi
"$bin" serve --port 8080 --ws-port 0 --data "$work/data" --web "$src/web" \
  --migrations "$src/migrations" --models "$src/models" --port-file "$work/ports.json" \
  >"$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 300); do [[ -s "$work/ports.json" ]] && break; sleep 0.1; done
[[ -s "$work/ports.json" ]] || { echo "artiqn serve did not start:" >&2; cat "$work/server.log" >&2; exit 1; }

cd "$work"
echo "== the passing block"
bash -e pass.sh
[[ "$(jq .pass report.json)" == true ]]

echo "== the failing block (must exit non-zero)"
if bash -e fail.sh; then
  echo "the failing block exited 0" >&2
  exit 1
fi
[[ "$(jq .pass report.json)" == false ]]
[[ "$(jq '.thresholds[0].pass' report.json)" == false ]]
[[ "$(jq '.thresholds[0].judged_on < 0.9' report.json)" == true ]]
echo "== scripts/ci-gate, the same session as a script"
"$src/scripts/ci-gate" http://127.0.0.1:8080 >ci-gate.log
[[ "$(jq .pass report.json)" == true ]]
echo "readme_ci: both blocks and scripts/ci-gate behave as the README says"
