/// @file hf_cortex_image.c
/// A bare-metal link image of the core: static state, one call into every module, no libc I/O.
/// It never runs on a board; it exists so that the linker resolves exactly what the core needs.
#include "hf_geometry.h"

static hf_vessel_t g_vessel;
static hf_cfgmat_t g_cfg;
volatile int32_t g_sink;

int main(void)
{
    g_vessel.n_thrusters = 1;
    g_vessel.thr[0].type = HF_THR_AZIMUTH;
    g_sink = (int32_t)hf_cfgmat_build(&g_cfg, &g_vessel);
    g_sink += (int32_t)hf_cfgmat_rank(&g_cfg, 3U);
    for (;;) {
    }
}
