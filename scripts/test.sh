#!/usr/bin/env bash
# The whole test suite, as the README gives it and CI runs it:
#   1. Rust: unit tests and the verification suite, in release mode;
#   2. the PETSc backend's tests, in a `--features petsc` build;
#   3. Python: the post-processing tests, in a local virtual environment.
# It installs what it needs: Debian's GL/EGL libraries for off-screen
# rendering (when run as root and missing), and post/requirements.txt into .venv.
set -euo pipefail
cd "$(dirname "$0")/.."

needed=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libx11-6 libxrender1)
missing=()
for p in "${needed[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "installing ${missing[*]} (off-screen rendering for post/)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "warning: missing ${missing[*]}; the rendering tests may fail (apt-get install them)" >&2
  fi
fi

cargo test --release

# 2. The PETSc Krylov backend (cargo feature `petsc`): only its own tests
#    and the two-process MPI run's; the rest of the suite is the default
#    build's (the time budget). Debian's libpetsc-real-dev (PETSc 3.18 with
#    OpenMPI and hypre) and openmpi-bin (mpirun) are installed when missing
#    and run as root; otherwise the step is skipped with a warning, so a
#    machine without PETSc still runs steps 1 and 3.
petsc_pc=$(ls -d /usr/lib/petscdir/*/*-real/lib/pkgconfig 2>/dev/null | head -1 || true)
if [ -z "$petsc_pc" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "installing libpetsc-real-dev (the petsc feature's tests)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libpetsc-real-dev openmpi-bin >/dev/null
  petsc_pc=$(ls -d /usr/lib/petscdir/*/*-real/lib/pkgconfig 2>/dev/null | head -1 || true)
fi
if [ -n "$petsc_pc" ]; then
  cargo test --release --features petsc --test linear_petsc --test mpi
else
  echo "warning: PETSc not installed (apt-get install libpetsc-real-dev); skipping the petsc feature's tests" >&2
fi

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install -q --disable-pip-version-check -r post/requirements.txt
VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow BIPHASIC="$PWD/target/release/biphasic" .venv/bin/python -m pytest -q post/tests
