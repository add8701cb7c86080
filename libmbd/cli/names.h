/* names.h - a hash set of strings with an index each: the CSV header's column names and the
 * model's DOF names, looked up in constant time (headers of 100,000s of columns). */
#ifndef MBD_CLI_NAMES_H
#define MBD_CLI_NAMES_H

#include <stddef.h>

typedef struct name_entry {
    const char *name;     /* borrowed: must outlive the table */
    size_t len;
    int index;
} name_entry;

typedef struct name_table {
    name_entry *slot;     /* open addressing, a power of two, at most half full */
    size_t mask;
} name_table;

/* Room for n names. Returns 0, or -1 when out of memory. */
int names_init(name_table *t, size_t n);
void names_free(name_table *t);
/* Adds name (len bytes) with index. Returns 0, or the index the name already had + 1 when
 * it is there already (not added), or -1 when the table is full. */
long names_add(name_table *t, const char *name, size_t len, int index);
/* The index of name (len bytes), or -1. */
int names_find(const name_table *t, const char *name, size_t len);

#endif /* MBD_CLI_NAMES_H */
