/*
 * test_docs.c - the documentation names only what exists, and its C compiles.
 *
 * Run from the repository's top folder (as make test does). For README.md and docs/NAME.md:
 * - every repository path (libmbd/..., examples/..., tests/..., bench/..., docs/...,
 *   python/...) and every relative link target exists; paths with a placeholder (NAME,
 *   MODEL, BUILD, ...) or a wildcard are skipped;
 * - every C file named alone in inline code (`joint.h`, `model.c`) exists somewhere in
 *   the tree, and in `file.c: name` the name occurs in that file;
 * - every public name mbd_xxx occurs outside comments in the headers libmbd/include/NAME.h
 *   (or, unless written as a call, in libmbd/src/: internal types such as mbd_body; or as
 *   a quoted word in the tool's or the benchmarks' sources: a command-line argument), and
 *   every internal name mbd__xxx outside comments in libmbd/src/;
 * - every ```c block of README.md, docs/api.md and docs/simulation.md compiles with $CC
 *   (default cc): a block with a main function as it stands, any other as the body of a
 *   function that declares the variables such fragments use (see FRAGMENT_PRELUDE).
 * docs/api.md's tutorial block is examples/tutorial/main.c as it stands.
 * One test feeds the checker a wrong path, a wrong name and a broken block, so that it is
 * seen to fail.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <ctype.h>
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "testutil.h"

/* ---- small text helpers ------------------------------------------------------------------ */

static char *read_all(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 4096, n = 0;
    char *s = malloc(cap);
    size_t got;
    while (s && (got = fread(s + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (cap - n < 2) {
            char *t = realloc(s, cap *= 2);
            if (!t) {
                free(s);
                s = NULL;
            }
            s = t;
        }
    }
    fclose(f);
    if (s)
        s[n] = '\0';
    return s;
}

static void append(char **buf, size_t *len, const char *s)
{
    size_t n = strlen(s);
    char *t = realloc(*buf, *len + n + 2);
    assert_non_null(t);
    memcpy(t + *len, s, n);
    t[*len + n] = '\n';
    t[*len + n + 1] = '\0';
    *buf = t;
    *len += n + 1;
}

static int is_ident(int c) { return isalnum((unsigned char)c) || c == '_'; }

/* whether word occurs in text with no identifier character on either side */
static int has_word(const char *text, const char *word)
{
    size_t n = strlen(word);
    for (const char *p = strstr(text, word); p; p = strstr(p + 1, word))
        if ((p == text || !is_ident(p[-1])) && !is_ident(p[n]))
            return 1;
    return 0;
}

/* C source with its comments blanked out (strings are left as they are) */
static void strip_comments(char *s)
{
    for (char *p = s; *p; p++) {
        if (p[0] == '/' && p[1] == '*') {
            char *e = strstr(p + 2, "*/");
            char *end = e ? e + 2 : p + strlen(p);
            for (; p < end; p++)
                if (*p != '\n')
                    *p = ' ';
            p--;
        } else if (p[0] == '/' && p[1] == '/') {
            for (; *p && *p != '\n'; p++)
                *p = ' ';
            if (!*p)
                break;
        }
    }
}

static int line_of(const char *text, const char *at)
{
    int line = 1;
    for (const char *p = text; p < at; p++)
        line += *p == '\n';
    return line;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* ---- what the tree holds ----------------------------------------------------------------- */

typedef struct tree {
    char **files;        /* every file under the source folders, as a path */
    int nfiles;
    char *api;           /* the public headers without comments */
    char *internal;      /* libmbd/src/ without comments */
    char *programs;      /* the tool's and the benchmarks' sources, as they are */
} tree;

static void walk(tree *t, const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(path, &st) != 0)
            continue;
        if (S_ISDIR(st.st_mode)) {
            walk(t, path);
        } else {
            char **f = realloc(t->files, (size_t)(t->nfiles + 1) * sizeof *f);
            assert_non_null(f);
            t->files = f;
            t->files[t->nfiles++] = strdup(path);
        }
    }
    closedir(d);
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && strcmp(s + n - k, suffix) == 0;
}

static void tree_load(tree *t)
{
    memset(t, 0, sizeof *t);
    static const char *const dirs[] = { "libmbd", "examples", "tests", "bench", "docs", "python" };
    for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; i++)
        walk(t, dirs[i]);
    size_t na = 0, ni = 0, np = 0;
    for (int i = 0; i < t->nfiles; i++) {
        const char *f = t->files[i];
        if ((strncmp(f, "libmbd/cli/", 11) == 0 || strncmp(f, "bench/", 6) == 0)
            && ends_with(f, ".c")) {
            char *s = read_all(f);
            assert_non_null(s);
            append(&t->programs, &np, s);
            free(s);
        }
        int api = strncmp(f, "libmbd/include/", 15) == 0 && ends_with(f, ".h");
        int internal = strncmp(f, "libmbd/src/", 11) == 0 && (ends_with(f, ".c") || ends_with(f, ".h"));
        if (!api && !internal)
            continue;
        char *s = read_all(f);
        assert_non_null(s);
        strip_comments(s);
        append(api ? &t->api : &t->internal, api ? &na : &ni, s);
        free(s);
    }
    assert_non_null(t->api);
    assert_non_null(t->internal);
}

static void tree_free(tree *t)
{
    for (int i = 0; i < t->nfiles; i++)
        free(t->files[i]);
    free(t->files);
    free(t->api);
    free(t->internal);
    free(t->programs);
}

/* a file of the tree by its path, or by its name alone when name has no '/' */
static const char *find_file(const tree *t, const char *name)
{
    int bare = strchr(name, '/') == NULL;
    for (int i = 0; i < t->nfiles; i++) {
        const char *f = t->files[i];
        const char *base = strrchr(f, '/');
        if (bare ? strcmp(base ? base + 1 : f, name) == 0 : strcmp(f, name) == 0)
            return f;
    }
    return NULL;
}

/* ---- the checks on one document ---------------------------------------------------------- */

static int quiet;   /* the checker's own test expects its failures: no report */

static int problem(const char *doc, const char *text, const char *at, const char *fmt, ...)
{
    if (quiet)
        return 1;
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s:%d: ", doc, line_of(text, at));
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return 1;
}

static int is_path_char(int c)
{
    return isalnum((unsigned char)c) || c == '_' || c == '-' || c == '.' || c == '/' || c == '*'
           || c == '<' || c == '>';
}

/* placeholders that stand for a name the reader chooses */
static int has_placeholder(const char *path)
{
    static const char *const ph[] = { "NAME", "MODEL", "BUILD", "PREFIX", "ALG", "*", "<", "..." };
    for (size_t i = 0; i < sizeof ph / sizeof ph[0]; i++)
        if (strstr(path, ph[i]))
            return 1;
    return 0;
}

/* repository paths anywhere in the text (code blocks included) */
static int check_repo_paths(const char *doc, const char *text)
{
    static const char *const roots[] = { "libmbd/", "examples/", "tests/", "bench/", "docs/", "python/" };
    int bad = 0;
    for (const char *p = text; *p; p++) {
        if (p > text && (is_path_char(p[-1]) || p[-1] == '$'))
            continue;
        for (size_t r = 0; r < sizeof roots / sizeof roots[0]; r++) {
            size_t n = strlen(roots[r]);
            if (strncmp(p, roots[r], n) != 0)
                continue;
            char path[512];
            size_t k = 0;
            while (is_path_char(p[k]) && k < sizeof path - 1) {
                path[k] = p[k];
                k++;
            }
            path[k] = '\0';
            int placeholder = has_placeholder(path);
            while (k > n && strchr(".,:;/", path[k - 1]))
                path[--k] = '\0';
            if (k > n && !placeholder && !exists(path))
                bad += problem(doc, text, p, "`%s` does not exist", path);
            p += k ? k - 1 : 0;
            break;
        }
    }
    return bad;
}

/* markdown link targets, relative to the document's folder */
static int check_links(const char *doc, const char *text, const char *dir)
{
    int bad = 0;
    for (const char *p = strstr(text, "]("); p; p = strstr(p + 2, "](")) {
        const char *s = p + 2, *e = strchr(s, ')');
        if (!e || e - s > 400 || *s == '#' || strncmp(s, "http", 4) == 0
            || strncmp(s, "mailto:", 7) == 0)
            continue;
        char target[512], path[1024];
        size_t n = (size_t)(e - s);
        memcpy(target, s, n);
        target[n] = '\0';
        char *hash = strchr(target, '#');
        if (hash)
            *hash = '\0';
        snprintf(path, sizeof path, "%s%s", dir, target);
        if (target[0] && !exists(path))
            bad += problem(doc, text, p, "link target `%s` does not exist", target);
    }
    return bad;
}

/* file names alone in inline code, and `file.c: name` */
static int check_inline_files(const char *doc, const char *text, const tree *t)
{
    static const char *const exts[] = { ".c", ".h" };
    int bad = 0;
    for (const char *p = strchr(text, '`'); p; p = strchr(p + 1, '`')) {
        if (p[1] == '`') {              /* a fence: skip to its end */
            const char *e = strstr(p + 3, "\n```");
            if (!e)
                break;
            p = strchr(e + 4, '\n');
            if (!p)
                break;
            continue;
        }
        const char *e = strchr(p + 1, '`');
        if (!e || memchr(p + 1, '\n', (size_t)(e - p - 1)))
            continue;
        char span[512];
        size_t n = (size_t)(e - p - 1) < sizeof span - 1 ? (size_t)(e - p - 1) : sizeof span - 1;
        memcpy(span, p + 1, n);
        span[n] = '\0';
        /* the first word, up to a ':' or a blank */
        char file[256];
        size_t k = 0;
        while (span[k] && span[k] != ':' && span[k] != ' ' && k < sizeof file - 1) {
            file[k] = span[k];
            k++;
        }
        file[k] = '\0';
        int is_file = 0;
        for (size_t x = 0; x < sizeof exts / sizeof exts[0]; x++)
            is_file |= ends_with(file, exts[x]) && strlen(file) > strlen(exts[x]);
        if (is_file && !has_placeholder(file)) {
            /* a path is check_repo_paths' business; here only the name in it */
            const char *f = find_file(t, file);
            if (!f && strchr(file, '/') == NULL) {
                bad += problem(doc, text, p, "`%s` is in no folder of the tree", file);
            } else if (f && span[k] == ':' && span[k + 1] == ' ') {
                /* `file.c: name`: name must occur in that file */
                char name[128];
                size_t m = 0;
                const char *q = span + k + 2;
                while (is_ident(q[m]) && m < sizeof name - 1) {
                    name[m] = q[m];
                    m++;
                }
                name[m] = '\0';
                char *src = m ? read_all(f) : NULL;
                if (m && (!src || !has_word(src, name)))
                    bad += problem(doc, text, p, "`%s` is not in %s", name, f);
                free(src);
            }
        }
        p = e;
    }
    return bad;
}

/* mbd_xxx in the public headers, mbd__xxx in the library's sources */
static int check_names(const char *doc, const char *text, const tree *t)
{
    int bad = 0;
    for (const char *p = strstr(text, "mbd_"); p; p = strstr(p + 1, "mbd_")) {
        if (p > text && (is_ident(p[-1]) || p[-1] == '.' || p[-1] == '/' || p[-1] == '-'))
            continue;
        char name[128];
        size_t k = 0;
        while (is_ident(p[k]) && k < sizeof name - 1) {
            name[k] = p[k];
            k++;
        }
        name[k] = '\0';
        if (p[k] == '.' && isalpha((unsigned char)p[k + 1]))
            continue;                   /* a file name: mbd_sim.h */
        int internal = strncmp(name, "mbd__", 5) == 0;
        if (k <= 5 || p[k] == '*')
            continue;                   /* a family: mbd_constraints_add_* */
        /* a call must be public; an internal type (mbd_body) may be named as such */
        int call = p[k] == '(';
        int found = internal ? has_word(t->internal, name)
                             : has_word(t->api, name) || (!call && has_word(t->internal, name));
        if (!found && t->programs) {
            /* a word a program takes on its command line: "mbd_id" in its source */
            char quoted[132];
            snprintf(quoted, sizeof quoted, "\"%s\"", name);
            found = strstr(t->programs, quoted) != NULL;
        }
        if (!found)
            bad += problem(doc, text, p, internal ? "`%s` is not in libmbd/src"
                                                  : "`%s` is not declared in libmbd/include",
                           name);
    }
    return bad;
}

/* ---- compiling the C blocks -------------------------------------------------------------- */

/* what a fragment may use without declaring it; the block itself is an inner scope */
static const char FRAGMENT_PRELUDE[] =
    "#include <stdio.h>\n#include <stdlib.h>\n#include <string.h>\n#include \"mbd.h\"\n"
    "void docs_fragment(void);\n"
    "void docs_fragment(void)\n{\n"
    "    mbd_model *model = NULL; mbd_data *data = NULL;\n"
    "    double q[64] = { 0 }, qd[64] = { 0 }, qdd[64] = { 0 }, tau[64] = { 0 };\n"
    "    double M[64 * 64], h[64], wrench[6], w[6];\n"
    "    int rc = 0;\n"
    "    (void)model; (void)data; (void)q; (void)qd; (void)qdd; (void)tau; (void)M; (void)h;\n"
    "    (void)wrench; (void)w; (void)rc;\n"
    "    {\n";

static int compile_block(const char *doc, const char *text, const char *at, const char *code,
                         size_t n, const char *dir)
{
    char src[1100], err[1100], cmd[4096];
    static int count;
    snprintf(src, sizeof src, "%s/block%d.c", dir, ++count);
    snprintf(err, sizeof err, "%s/block%d.err", dir, count);
    FILE *f = fopen(src, "w");
    assert_non_null(f);
    char *body = strndup(code, n);
    assert_non_null(body);
    int whole = strstr(body, "main(") != NULL;
    if (whole)
        fprintf(f, "%s", body);
    else
        fprintf(f, "%s%s\n    }\n}\n", FRAGMENT_PRELUDE, body);
    fclose(f);
    free(body);
    const char *cc = getenv("CC");
    snprintf(cmd, sizeof cmd,
             "%s -std=c11 -Wall -Wextra -pedantic -Werror -Wno-unused-variable "
             "-Wno-unused-but-set-variable -Wno-unused-parameter -D_POSIX_C_SOURCE=200809L "
             "-Ilibmbd/include -fsyntax-only %s 2>%s",
             cc && *cc ? cc : "cc", src, err);
    int status = system(cmd);
    if (status == 0)
        return 0;
    problem(doc, text, at, "this C block does not compile (%s):", src);
    if (quiet)
        return 1;
    char *msg = read_all(err);
    fprintf(stderr, "%s\n", msg ? msg : "(no compiler output)");
    free(msg);
    return 1;
}

static int check_c_blocks(const char *doc, const char *text, const char *dir)
{
    int bad = 0;
    for (const char *p = strstr(text, "```c\n"); p; p = strstr(p + 1, "```c\n")) {
        const char *code = p + 5, *end = strstr(code, "\n```");
        if (!end)
            return bad + problem(doc, text, p, "unterminated code block");
        bad += compile_block(doc, text, p, code, (size_t)(end - code + 1), dir);
        p = end + 1;
    }
    return bad;
}

/* every check on one document's text; dir is its folder ("" or "docs/") */
static int check_doc(const char *doc, const char *text, const char *dir, const tree *t,
                     int compile, const char *tmp)
{
    int bad = check_repo_paths(doc, text) + check_links(doc, text, dir)
              + check_inline_files(doc, text, t) + check_names(doc, text, t);
    if (compile)
        bad += check_c_blocks(doc, text, tmp);
    return bad;
}

static char *make_tmp(void)
{
    static char dir[64];
    strcpy(dir, "/tmp/mbd-test-docs-XXXXXX");
    assert_non_null(mkdtemp(dir));
    return dir;
}

static void remove_tmp(const char *dir)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

/* ---- tests ------------------------------------------------------------------------------- */

static void test_docs_name_what_exists(void **state)
{
    (void)state;
    if (!exists("docs/api.md") || !exists("libmbd/include/mbd.h"))
        fail_msg("run from the repository's top folder");
    tree t;
    tree_load(&t);
    const char *tmp = make_tmp();
    int bad = 0, docs = 0;
    char *readme = read_all("README.md");
    assert_non_null(readme);
    bad += check_doc("README.md", readme, "", &t, 1, tmp);
    free(readme);
    for (int i = 0; i < t.nfiles; i++) {
        const char *f = t.files[i];
        if (strncmp(f, "docs/", 5) != 0 || strchr(f + 5, '/') || !ends_with(f, ".md"))
            continue;
        char *text = read_all(f);
        assert_non_null(text);
        int compile = strcmp(f, "docs/api.md") == 0 || strcmp(f, "docs/simulation.md") == 0;
        bad += check_doc(f, text, "docs/", &t, compile, tmp);
        free(text);
        docs++;
    }
    remove_tmp(tmp);
    tree_free(&t);
    assert_true(docs >= 5);
    if (bad)
        fail_msg("%d problem(s) in the docs, listed above", bad);
}

/* the checker itself: each kind of mistake is found, and a correct text passes */
static void test_checker_finds_mistakes(void **state)
{
    (void)state;
    tree t;
    tree_load(&t);
    const char *tmp = make_tmp();
    static const char good[] =
        "See `libmbd/include/mbd.h`, [the API](api.md), `joint.h` and "
        "`rotation.c: mbd_rotation_from_tait_bryan`, and call `mbd_inverse_dynamics()`.\n"
        "```c\nmbd_model *m = mbd_model_create();\nmbd_model_free(m);\n```\n";
    assert_int_equal(check_doc("good.md", good, "docs/", &t, 1, tmp), 0);
    quiet = 1;
    assert_int_equal(check_doc("bad.md", "see `libmbd/src/no_such_file.c`\n", "docs/", &t, 0, tmp), 1);
    assert_int_equal(check_doc("bad.md", "see examples/nothing/main.c.\n", "docs/", &t, 0, tmp), 1);
    assert_int_equal(check_doc("bad.md", "[x](no_such_page.md)\n", "docs/", &t, 0, tmp), 1);
    assert_int_equal(check_doc("bad.md", "`no_such_file.c`\n", "docs/", &t, 0, tmp), 1);
    assert_int_equal(check_doc("bad.md", "`joint.c: mbd__no_such_step`\n", "docs/", &t, 0, tmp), 2);
    assert_int_equal(check_doc("bad.md", "call `mbd_no_such_function()`\n", "docs/", &t, 0, tmp), 1);
    assert_int_equal(check_doc("bad.md", "```c\nmbd_model *m = mbd_no_such(3);\n```\n", "docs/",
                               &t, 1, tmp), 2);
    assert_int_equal(check_doc("bad.md", "```c\nint x = ;\n```\n", "docs/", &t, 1, tmp), 1);
    quiet = 0;
    remove_tmp(tmp);
    tree_free(&t);
}

/* api.md's tutorial is the program make builds and test_tutorial runs, character for character */
static void test_api_tutorial_is_the_example(void **state)
{
    (void)state;
    char *doc = read_all("docs/api.md"), *prog = read_all("examples/tutorial/main.c");
    assert_non_null(doc);
    assert_non_null(prog);
    const char *start = strstr(doc, "```c\n/* tutorial.c - ");
    if (!start)
        fail_msg("docs/api.md has no C block starting with /* tutorial.c - */");
    start += 5;
    const char *end = strstr(start, "\n```");
    assert_non_null(end);
    size_t n = (size_t)(end - start + 1);
    if (n != strlen(prog) || memcmp(start, prog, n) != 0)
        fail_msg("docs/api.md's tutorial (line %d) differs from examples/tutorial/main.c",
                 line_of(doc, start));
    free(doc);
    free(prog);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_api_tutorial_is_the_example),
        cmocka_unit_test(test_checker_finds_mistakes),
        cmocka_unit_test(test_docs_name_what_exists),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
