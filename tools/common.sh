# Sourced by the tools/ scripts: paths and small helpers shared by setup, test, demo and bench.
HF_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
HF_CACHE=${HF_CACHE:-/var/cache/holdfast}
HF_VENV="$HF_CACHE/venv"
HF_PY="$HF_VENV/bin/python"
export HF_ROOT HF_CACHE HF_VENV HF_PY
# LCM from the PyPI wheel: lcm-gen, liblcm and lcmConfig.cmake live inside the venv.
HF_LCM_PREFIX=$("$HF_PY" -c 'import lcm, os; print(os.path.dirname(os.path.dirname(lcm.__file__)))' 2>/dev/null || true)
export HF_LCM_PREFIX
# The aarch64 build of the same LCM (tools/setup unpacks PyPI's aarch64 wheel there): liblcm and
# headers for the vehicle-computer cross build. cmake/FindHfLcm.cmake reads this variable and
# falls back to the same path, so the aarch64 preset needs no -D for it.
HF_LCM_PREFIX_AARCH64=${HF_LCM_PREFIX_AARCH64:-$HF_CACHE/lcm-1.5.3-aarch64}
export HF_LCM_PREFIX_AARCH64
hf_step() { printf '\n==== %s ====\n' "$*"; }
