/* numfmt.c - exact decimal conversions (see numfmt.h). */
#include "numfmt.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int num_parse(const char *s, size_t len, double *x)
{
    if (len == 0 || s[len] != '\0')
        return -1;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end != s + len || !isfinite(v))
        return -1;
    *x = v;
    return 0;
}

size_t num_format(double x, char *out)
{
    int n = 0;
    for (int p = 1; p <= 17; p++) {
        n = snprintf(out, NUM_FORMAT_MAX, "%.*g", p, x);
        if (!isfinite(x) || strtod(out, NULL) == x)
            break;
    }
    return (size_t)n;
}

size_t num_format_digits(double x, int digits, char *out)
{
    return (size_t)snprintf(out, NUM_FORMAT_MAX, "%.*g", digits, x);
}
