#!/usr/bin/env bash
# The Debian package as a user gets it: cpack -G DEB from this build, its declared
# dependencies, and its contents unpacked and run (mtk convert; import mtk when the module
# is built). `apt-get install ./mtk_*.deb` puts the same files under /usr.
#   package_test.sh BUILD_DIR SOURCE_DIR PYTHON
set -euo pipefail
build="$1" source="$2" python="${3:-}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cpack --config "$build/CPackConfig.cmake" -G DEB -B "$work/out" >"$work/cpack.log" 2>&1 || { cat "$work/cpack.log"; exit 1; }
deb=$(ls "$work"/out/mtk_*.deb)
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for needed in libassimp5 libopenexr libcairo2 libeigen3-dev; do
  case "$depends" in *"$needed"*) ;; *) echo "the package does not declare $needed"; exit 1 ;; esac
done
dpkg-deb -x "$deb" "$work/root"
"$source/tests/sdk/runpath_check.sh" "$work/root"
for file in usr/bin/mtk usr/lib/libmtk.so usr/lib/libmtk_core.so usr/include/mtk/mtk.hpp usr/lib/cmake/mtk/mtkConfig.cmake usr/lib/pkgconfig/mtk.pc; do
  [ -e "$work/root/$file" ] || { echo "missing from the package: /$file"; exit 1; }
done
[ ! -e "$work/root/usr/include/mtk/detail" ] || { echo "parser internals are in the package"; exit 1; }
"$work/root/usr/bin/mtk" convert "$source/examples/data/07_01.amc" "$work/walk.bvh"
"$work/root/usr/bin/mtk" info "$work/walk.bvh" | grep -Eq "^frames: +316$" || { echo "the packaged mtk wrote a wrong clip"; exit 1; }
if [ -n "$python" ] && [ -e "$build/python/mtk/__init__.py" ]; then
  case "$depends" in *python3-numpy*) ;; *) echo "the package does not declare python3-numpy"; exit 1 ;; esac
  PYTHONPATH="$work/root/usr/lib/python3/dist-packages" "$python" -c "
import mtk, sys
assert mtk.__file__.startswith('$work/root/'), mtk.__file__
clip = mtk.read('$work/walk.bvh')
assert clip.frames == 316 and clip.positions().shape == (316, 31, 3)
print('import mtk:', mtk.__file__)
"
fi
# cmake --install to another prefix puts the module where that prefix's Python finds it.
if [ -n "$python" ] && [ -e "$build/python/mtk/__init__.py" ]; then
  cmake --install "$build" --prefix "$work/prefix" >/dev/null
  "$source/tests/sdk/runpath_check.sh" "$work/prefix"
  site=$("$python" -c 'import sys; print(f"lib/python{sys.version_info.major}.{sys.version_info.minor}/dist-packages")')
  PYTHONPATH="$work/prefix/$site" "$python" -c "
import mtk
assert mtk.__file__.startswith('$work/prefix/'), mtk.__file__
assert mtk.read('$work/walk.bvh').frames == 316
"
fi
echo "package ok: $(basename "$deb")"
