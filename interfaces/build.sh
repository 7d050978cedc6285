#!/usr/bin/env bash
# Build every ROS interface package under interfaces/ into the venv given (its prefix: the libraries land in
# <venv>/lib, which the ROS wheels put on the library path, the Python package in its site-packages, the ament
# index and the definitions in <venv>/share), with the ROS toolchain from PyPI and the system's cmake and gcc.
#   interfaces/build.sh .venv
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="$(cd "$1" && pwd)"
build_root="${here}/../build/interfaces"
for pkg_xml in "${here}"/*/package.xml; do
  pkg_dir="$(dirname "${pkg_xml}")"
  pkg="$(basename "${pkg_dir}")"
  echo "interfaces: building ${pkg}"
  rm -rf "${build_root}/${pkg}"
  mkdir -p "${build_root}/${pkg}"
  (
    cd "${build_root}/${pkg}"
    export CMAKE_PREFIX_PATH="${venv}" AMENT_PREFIX_PATH="${venv}" PATH="${venv}/bin:${PATH}"
    cmake "${pkg_dir}" -DCMAKE_INSTALL_PREFIX="${venv}" -DPython3_EXECUTABLE="${venv}/bin/python" \
      -DBUILD_TESTING=OFF > cmake.log 2>&1 || { tail -30 cmake.log; exit 1; }
    make -j2 > make.log 2>&1 || { tail -30 make.log; exit 1; }
    make install > install.log 2>&1 || { tail -30 install.log; exit 1; }
  )
done
