# Sourced by sanitize.sh and fuzz.sh: configures build_sanitize/, the clang build in which
# every target is compiled with AddressSanitizer, UndefinedBehaviorSanitizer and libFuzzer's
# coverage instrumentation, so the unit tests and the fuzz targets share one compile. Static
# libraries: libFuzzer sees the coverage of the code linked into the fuzz target itself.
# Sets MLM_SANITIZE_DIR; `sanitize_build <targets...>` builds them.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
MLM_SANITIZE_DIR="${MLM_SANITIZE_DIR:-${MLM_ROOT}/build_sanitize}"
export MLM_SANITIZE_DIR
_sanitize_flags="-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer"
_sanitize_flags+=" -fno-sanitize-recover=undefined -gline-tables-only"
_sanitize_flags+=" -DMLM_SANITIZE=1"  # for the few tests that bound a time
# Configured on every run, so that these flags are the build's even in an older folder.
mkdir -p "${MLM_SANITIZE_DIR}"
cmake -S "${MLM_ROOT}" -B "${MLM_SANITIZE_DIR}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DMLM_FUZZ=ON -DBUILD_SHARED_LIBS=OFF \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON \
  -DCMAKE_C_FLAGS="${_sanitize_flags}" -DCMAKE_CXX_FLAGS="${_sanitize_flags}" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" > "${MLM_SANITIZE_DIR}/configure.log" 2>&1 \
  || { cat "${MLM_SANITIZE_DIR}/configure.log" >&2; exit 1; }
sanitize_build() {
  cmake --build "${MLM_SANITIZE_DIR}" -- -j"${JOBS:-$(nproc)}" "$@"
}
