/* numfmt.h - decimal text to double and back, exactly, for the mbd tool's CSV files. */
#ifndef MBD_CLI_NUMFMT_H
#define MBD_CLI_NUMFMT_H

#include <stddef.h>

/* The room num_format needs: its longest text is 25 bytes with the NUL
 * ("-2.2250738585072014e-308"); the rest lets it lay digits out in copies of fixed length. */
#define NUM_FORMAT_MAX 48

/* Parses s[0..len) as a whole as a finite decimal number (the syntax of strtod: sign,
 * digits with an optional point, optional exponent; also hexadecimal floats), rounded to
 * the nearest double, ties to even. Returns 0, or -1 (and *x untouched) for an empty field,
 * trailing text, NaN, Inf or a number too large for a double. */
int num_parse(const char *s, size_t len, double *x);

/* The fast path of num_parse, for a reader that finds a field's end as it goes: parses the
 * plain decimal number at s (reading no further than end) and returns 1 with *x and *stop
 * (the first character after it), or 0 when it cannot decide there: not a plain decimal
 * (hexadecimal, inf, a blank), more than 19 digits, or a value whose rounding needs the
 * exact slow path. On 0 call num_parse on the whole field, which decides every case. */
int num_parse_prefix(const char *s, const char *end, double *x, const char **stop);

/* Parses up to n comma-separated numbers at s (reading no further than end) into x, each
 * as num_parse_prefix reads it and each ending at a comma or at end; stops at the first
 * that does not (num_parse then decides that field). Returns the count parsed; *stop is
 * the end of the last one parsed (a comma or end), or s when none. */
size_t num_parse_list(const char *s, const char *end, double *x, size_t n, const char **stop);

/* Writes x in the fewest significant digits that parse back to exactly x (the one nearest
 * x among those), in plain notation for decimal exponents -5..15 and as d.ddde+XX
 * otherwise; "-0" for negative zero, "inf", "-inf" and "nan" for the non-finite. Returns
 * the length; out gets a NUL too and needs NUM_FORMAT_MAX bytes. */
size_t num_format(double x, char *out);

/* x in `digits` significant digits (1..17), like printf's %.*g. Returns the length. */
size_t num_format_digits(double x, int digits, char *out);

#endif /* MBD_CLI_NUMFMT_H */
