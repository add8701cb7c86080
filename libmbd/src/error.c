/* error.c - status names and the per-thread message of the last failure or warning. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include "internal.h"

static _Thread_local char last_message[512];

const char *mbd_status_name(int status)
{
    switch (status) {
    case MBD_OK: return "MBD_OK";
    case MBD_WARNING: return "MBD_WARNING";
    case MBD_ERR_NULL: return "MBD_ERR_NULL";
    case MBD_ERR_ARGUMENT: return "MBD_ERR_ARGUMENT";
    case MBD_ERR_INERTIA: return "MBD_ERR_INERTIA";
    case MBD_ERR_NONFINITE: return "MBD_ERR_NONFINITE";
    case MBD_ERR_NOMEM: return "MBD_ERR_NOMEM";
    case MBD_ERR_SINGULAR: return "MBD_ERR_SINGULAR";
    case MBD_ERR_MISUSE: return "MBD_ERR_MISUSE";
    case MBD_ERR_PARSE: return "MBD_ERR_PARSE";
    case MBD_ERR_IO: return "MBD_ERR_IO";
    default: return "MBD_UNKNOWN_STATUS";
    }
}

const char *mbd_last_message(void)
{
    return last_message;
}

int mbd__fail(int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(last_message, sizeof last_message, fmt, ap);
    va_end(ap);
    return status;
}

int mbd__find_nonfinite(const double *x, int n)
{
    if (mbd__all_finite(x, n))
        return -1;
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return i;
    return -1;
}

int mbd__check_result_slow(const char *fn)
{
    return mbd__fail(MBD_ERR_NONFINITE, "%s: the result overflowed (inputs too large)", fn);
}
