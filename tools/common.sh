# Sourced by the tools/ scripts: paths and small helpers shared by setup, test, demo and bench.
HF_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
HF_CACHE=${HF_CACHE:-/var/cache/holdfast}
HF_VENV="$HF_CACHE/venv"
HF_PY="$HF_VENV/bin/python"
export HF_ROOT HF_CACHE HF_VENV HF_PY
# LCM from the PyPI wheel: lcm-gen, liblcm and lcmConfig.cmake live inside the venv.
HF_LCM_PREFIX=$("$HF_PY" -c 'import lcm, os; print(os.path.dirname(os.path.dirname(lcm.__file__)))' 2>/dev/null || true)
export HF_LCM_PREFIX
hf_step() { printf '\n==== %s ====\n' "$*"; }
