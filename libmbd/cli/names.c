/* names.c - the string hash set of names.h (FNV-1a, mixed; linear probing). */
#include "names.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t hash(const char *s, size_t len)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < len; i++)
        h = (h ^ (unsigned char)s[i]) * 1099511628211ull;
    /* the low bits of a product depend only on the low bits of its factors: mix the high
     * bits down, since the table indexes by the low ones */
    h ^= h >> 32;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 29;
    return h;
}

int names_init(name_table *t, size_t n)
{
    size_t cap = 16;
    while (cap < 2 * n + 2)
        cap *= 2;
    t->slot = calloc(cap, sizeof *t->slot);
    t->mask = cap - 1;
    return t->slot ? 0 : -1;
}

void names_free(name_table *t)
{
    free(t->slot);
    t->slot = NULL;
}

static name_entry *probe(const name_table *t, const char *name, size_t len)
{
    for (size_t i = (size_t)hash(name, len) & t->mask, k = 0; k <= t->mask;
         i = (i + 1) & t->mask, k++) {
        name_entry *e = &t->slot[i];
        if (!e->name || (e->len == len && memcmp(e->name, name, len) == 0))
            return e;
    }
    return NULL;
}

long names_add(name_table *t, const char *name, size_t len, int index)
{
    name_entry *e = probe(t, name, len);
    if (!e)
        return -1;
    if (e->name)
        return (long)e->index + 1;
    e->name = name;
    e->len = len;
    e->index = index;
    return 0;
}

int names_find(const name_table *t, const char *name, size_t len)
{
    name_entry *e = probe(t, name, len);
    return e && e->name ? e->index : -1;
}
