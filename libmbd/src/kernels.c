/* kernels.c - which kernel set a model runs (kernels.h): AVX2 + FMA where the CPU has both,
 * the portable one elsewhere or when the environment variable MBD_KERNELS is "portable". */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "kernels.h"

static int cpu_has_avx2_fma(void)
{
#if defined(MBD__HAVE_AVX2_SET)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
    return 0;
#endif
}

int mbd__kernels_default(void)
{
    /* read once; threads that race here all store the same value */
    static atomic_int chosen = -1;
    int set = atomic_load_explicit(&chosen, memory_order_relaxed);
    if (set < 0) {
        const char *env = getenv("MBD_KERNELS");
        int portable = env && strcmp(env, "portable") == 0;
        set = !portable && cpu_has_avx2_fma() ? MBD__KERNELS_AVX2 : MBD__KERNELS_PORTABLE;
        atomic_store_explicit(&chosen, set, memory_order_relaxed);
    }
    return set;
}

const char *mbd__kernels_name(int set)
{
    return set == MBD__KERNELS_AVX2 ? "avx2" : "portable";
}
