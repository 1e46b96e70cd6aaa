#!/usr/bin/env bash
# The release artefacts, checked as a user gets them: build the abi3 wheel and the sdist
# once into DIST (default dist/; the build reuses the cargo target dir, so after
# `pip install .` it is incremental), audit the wheel (manylinux tag) and the metadata
# (twine), then install the wheel with the test extras into a fresh virtual environment
# with no Rust toolchain on PATH and run the test suite against it from outside the
# repository. Called by .ci/run; runs on its own too: bash .ci/wheel.sh [DIST]
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd -P)
dist=$(mkdir -p "${1:-dist}" && cd "${1:-dist}" && pwd -P)
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 CARGO_TERM_COLOR=never
t0=$SECONDS
lap() { echo "   ($1: $((SECONDS - t0)) s)"; t0=$SECONDS; }

echo "== wheel: maturin build --release --locked, maturin sdist -> $dist"
rm -rf "$dist"/hexfeat-*.whl "$dist"/hexfeat-*.tar.gz "$dist/repaired"
python3 -m pip install -q auditwheel patchelf twine  # patchelf: for auditwheel repair
maturin build --release --locked --out "$dist"
maturin sdist --out "$dist"
lap "build"

wheels=("$dist"/hexfeat-*-abi3-*.whl)
sdists=("$dist"/hexfeat-*.tar.gz)
[[ ${#wheels[@]} -eq 1 && -f ${wheels[0]} ]] || { echo "expected one abi3 wheel in $dist" >&2; exit 1; }
[[ ${#sdists[@]} -eq 1 && -f ${sdists[0]} ]] || { echo "expected one sdist in $dist" >&2; exit 1; }
whl=${wheels[0]}

echo "== wheel: auditwheel (manylinux tag), twine check"
if [[ $(basename "$whl") != *manylinux* ]]; then
    auditwheel repair --wheel-dir "$dist/repaired" "$whl"
    rm -f "$whl"
    mv "$dist"/repaired/hexfeat-*.whl "$dist"/
    rmdir "$dist/repaired"
    wheels=("$dist"/hexfeat-*-abi3-*.whl)
    whl=${wheels[0]}
fi
audit=$(auditwheel show "$whl")
echo "$audit"
tr '\n' ' ' <<<"$audit" | grep -Eq 'platform tag: +"manylinux_[0-9]+_[0-9]+_x86_64"' \
    || { echo "auditwheel: $whl has no manylinux platform tag" >&2; exit 1; }
python3 -m twine check --strict "$whl" "${sdists[0]}"
# The sdist holds the lock file and its workspace resolves with it (no build: the
# source install of .ci/run already compiles the same crates).
sdist_dir=$(mktemp -d)
tar -xzf "${sdists[0]}" -C "$sdist_dir"
(cd "$sdist_dir"/hexfeat-* && test -f Cargo.lock && cargo metadata --locked --format-version 1 \
    >/dev/null)
rm -rf "$sdist_dir"
lap "audit"

echo "== wheel: a fresh virtual environment without Rust, the wheel with the test extras"
work=$(mktemp -d)
venv="$work/venv"
python3 -m venv "$venv"
# PATH without any directory holding a Rust toolchain (cargo, rustc, rustup).
norust_path=""
IFS=: read -ra path_dirs <<<"$PATH"
for d in "${path_dirs[@]}"; do
    [[ -z $d || -e $d/cargo || -e $d/rustc || -e $d/rustup ]] && continue
    norust_path+="${norust_path:+:}$d"
done
norust() {
    env -u CARGO_HOME -u RUSTUP_HOME -u RUSTUP_TOOLCHAIN -u CARGO_TARGET_DIR -u PYTHONPATH \
        -u PYTHONHOME VIRTUAL_ENV="$venv" PATH="$venv/bin:$norust_path" "$@"
}
norust python - <<'EOF'
import shutil
import sys

found = {t: shutil.which(t) for t in ("cargo", "rustc", "rustup")}
if any(found.values()):
    sys.exit(f"a Rust toolchain is still on PATH of the fresh environment: {found}")
if sys.prefix == sys.base_prefix:
    sys.exit(f"python {sys.executable} is not the fresh virtual environment's")
print(f"no cargo, no rustc, no rustup on PATH; python {sys.executable}")
EOF
# Binary packages only: nothing may need a compiler (hexfeat itself comes from the wheel).
norust python -m pip install -q --only-binary :all: "$whl[test]"
lap "install from the wheel"

echo "== wheel: the test suite against the installed wheel, from a copy of tests/ outside the repository"
cp -r tests "$work/tests"
cd "$work"
norust python - "$repo" <<'EOF'
import sys
from pathlib import Path

import hexfeat

where = Path(hexfeat.__file__).resolve()
repo = Path(sys.argv[1]).resolve()
print(f"hexfeat {hexfeat.__version__} imported from {where}")
if where.is_relative_to(repo):
    sys.exit(f"hexfeat was imported from the repository ({repo}), not from the wheel")
if not where.is_relative_to(Path(sys.prefix).resolve()):
    sys.exit(f"hexfeat was not imported from the fresh environment ({sys.prefix})")
EOF
norust python -m pytest tests -q -rs -p no:cacheprovider  # -rs: say why a test skipped
lap "tests against the wheel"
cd "$repo"
rm -rf "$work"
