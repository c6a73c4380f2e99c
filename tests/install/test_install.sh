#!/usr/bin/env bash
# Installs the build tree BUILD into a temporary prefix, then configures, builds and runs the
# consumer project CONSUMER against it (find_package(vbnoise), vbnoise::vbnoise), and checks
# that the installed CLI runs and the installed Python module imports.
set -euo pipefail
build=$1 consumer=$2 python=${3:-}
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix/usr" > "$prefix/install.log"
for f in include/vbnoise/estimate.hpp lib/libvbnoise.a bin/vbnoise \
         lib/cmake/vbnoise/vbnoiseConfig.cmake lib/cmake/vbnoise/vbnoiseConfigVersion.cmake; do
  [ -e "$prefix/usr/$f" ] || { echo "not installed: $f"; exit 1; }
done
"$prefix/usr/bin/vbnoise" --version
# The README's library example, verbatim: the C++ block of its "Library use" section.
readme=$(dirname "$0")/../../README.md
sed -n '/^## Library use/,/^## [^L]/p' "$readme" | sed -n '/^```cpp$/,/^```$/p' | sed '1d;$d' \
  > "$prefix/readme_example.cpp"
grep -q 'int main' "$prefix/readme_example.cpp" || { echo "no example in $readme"; exit 1; }
cmake -S "$consumer" -B "$prefix/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix/usr" -DREADME_EXAMPLE="$prefix/readme_example.cpp" \
  > "$prefix/configure.log" || { cat "$prefix/configure.log"; exit 1; }
cmake --build "$prefix/consumer" > "$prefix/build.log" || { cat "$prefix/build.log"; exit 1; }
"$prefix/consumer/app"
if [ -n "$python" ]; then
  module=$(find "$prefix/usr/lib" -name 'vbnoise*.so' | head -n 1)
  [ -n "$module" ] || { echo "the Python module is not installed"; exit 1; }
  PYTHONPATH=$(dirname "$module") "$python" -c "import vbnoise; print('python module', vbnoise.__version__)"
fi
echo "install test: ok"
