/* test_keys.c - key files, allow-lists and CURVE key files of a client
 * (proto/keys.h, proto/curve.h). */
#include "proto/curve.h"
#include "base/err.h"
#include "proto/keys.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zmq.h>

static char s_dir[256];

static int s_setup(void **state)
{
    (void)state;
    snprintf(s_dir, sizeof s_dir, "%s/tsimoa-keys.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return mkdtemp(s_dir) ? 0 : -1;
}

static int s_teardown(void **state)
{
    char cmd[512];
    (void)state;
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", s_dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void s_write(const char *path, const char *text, mode_t mode)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    assert_int_equal(chmod(path, mode), 0);
}

static void keygen_should_write_secret_0600_and_public_0644(void **state)
{
    char err[TS_ERRLEN], kp_path[4096], pp_path[4096], pub[KEYS_Z85_SIZE];
    keys_pair kp, back;
    struct stat st;
    mode_t old = umask(0);
    (void)state;

    assert_int_equal(keys_make_pair(&kp, err, sizeof err), 0);
    assert_int_equal(keys_write_pair(&kp, s_dir, "w1", 0, kp_path, pp_path, sizeof kp_path, err,
                                     sizeof err), 0);
    umask(old);
    assert_int_equal(stat(kp_path, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal(stat(pp_path, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0644);
    assert_int_equal(keys_load_secret(kp_path, &back, err, sizeof err), 0);
    assert_string_equal(back.public_key, kp.public_key);
    assert_string_equal(back.secret_key, kp.secret_key);
    assert_int_equal(keys_load_public(pp_path, pub, err, sizeof err), 0);
    assert_string_equal(pub, kp.public_key);
    /* a .pub is no secret key */
    assert_int_equal(keys_load_secret(pp_path, &back, err, sizeof err), TS_EINVAL);
    /* never replaced without force */
    assert_int_equal(keys_write_pair(&kp, s_dir, "w1", 0, NULL, NULL, 0, err, sizeof err),
                     TS_EINVAL);
    assert_non_null(strstr(err, "--force"));
    assert_int_equal(keys_write_pair(&kp, s_dir, "../evil", 0, NULL, NULL, 0, err, sizeof err),
                     TS_EINVAL);
}

/* a NAME.pub already there as a dangling symbolic link: refused up front,
 * and no NAME.key is left behind without its .pub */
static void keygen_should_leave_no_half_pair(void **state)
{
    char err[TS_ERRLEN], kpath[512], ppath[512];
    keys_pair kp;
    struct stat st;
    (void)state;

    assert_int_equal(keys_make_pair(&kp, err, sizeof err), 0);
    snprintf(kpath, sizeof kpath, "%s/half.key", s_dir);
    snprintf(ppath, sizeof ppath, "%s/half.pub", s_dir);
    assert_int_equal(symlink("nowhere.pub", ppath), 0);
    assert_int_equal(keys_write_pair(&kp, s_dir, "half", 0, NULL, NULL, 0, err, sizeof err),
                     TS_EINVAL);
    assert_non_null(strstr(err, "--force"));
    assert_int_equal(lstat(kpath, &st), -1);
    assert_int_equal(unlink(ppath), 0);
}

static void secret_load_should_refuse_group_or_world_readable_files(void **state)
{
    char err[TS_ERRLEN], path[512];
    keys_pair kp, back;
    (void)state;

    assert_int_equal(keys_make_pair(&kp, err, sizeof err), 0);
    assert_int_equal(keys_write_pair(&kp, s_dir, "b", 0, path, NULL, sizeof path, err, sizeof err), 0);
    assert_int_equal(chmod(path, 0644), 0);
    assert_int_equal(keys_load_secret(path, &back, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "chmod 600"));
    assert_int_equal(chmod(path, 0640), 0);
    assert_int_equal(keys_load_secret(path, &back, err, sizeof err), TS_EINVAL);
    assert_int_equal(chmod(path, 0400), 0);
    assert_int_equal(keys_load_secret(path, &back, err, sizeof err), 0);
    /* the public key of a readable .key file may still be loaded */
    assert_int_equal(chmod(path, 0644), 0);
    assert_int_equal(keys_load_public(path, back.public_key, err, sizeof err), 0);
    assert_string_equal(back.public_key, kp.public_key);
    assert_int_equal(keys_load_secret("/nonexistent/x.key", &back, err, sizeof err), TS_ENOTFOUND);
    assert_int_equal(keys_load_secret(s_dir, &back, err, sizeof err), TS_EINVAL); /* a directory */
}

/* A key file this process may not read (made by root for a service that
 * runs as its own user): the message names the user and the fix. As root
 * the load runs in a child that has become nobody (uid 65534), which may
 * not read root's 0600 file: give it to that user (chown); as another user
 * the file is its own, mode 0: its mode (chmod). A directory on the way
 * that may not be searched is named as such. */
static void load_should_name_the_user_who_may_not_read_the_file(void **state)
{
    char err[TS_ERRLEN], path[512], pub[KEYS_Z85_SIZE], hid[600], hidden[700];
    keys_pair kp, back;
    keys_allow *al = NULL;
    (void)state;

    int root = geteuid() == 0;
    assert_int_equal(keys_make_pair(&kp, err, sizeof err), 0);
    assert_int_equal(keys_write_pair(&kp, s_dir, "svc", 0, path, NULL, sizeof path, err, sizeof err), 0);
    char allow[600];
    snprintf(allow, sizeof allow, "%s/svc.allow", s_dir);
    s_write(allow, "# none\n", 0600);
    assert_int_equal(chmod(s_dir, 0755), 0);
    snprintf(hid, sizeof hid, "%s/hid", s_dir);
    assert_int_equal(mkdir(hid, 0700), 0);
    snprintf(hidden, sizeof hidden, "%s/k.key", hid);
    s_write(hidden, "x\n", 0600);
    if (!root) {
        assert_int_equal(chmod(path, 0), 0);
        assert_int_equal(chmod(allow, 0), 0);
        assert_int_equal(chmod(hid, 0), 0);
    }
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (root && (setgid(65534) != 0 || setuid(65534) != 0))
            _exit(10);
        char want[600];
        if (root)
            snprintf(want, sizeof want, "who may not read it: give it to that user, 'chown "
                     "nobody %s', keeping it mode 0600", path);
        else
            snprintf(want, sizeof want, "whose file it is, but its mode 0000 does not let it "
                     "read it: 'chmod 600 %s'", path);
        int rc = keys_load_secret(path, &back, err, sizeof err);
        if (rc != TS_EIO || !strstr(err, "Permission denied (this program runs as user ") ||
            !strstr(err, want)) {
            fprintf(stderr, "secret: %s\n", err);
            _exit(11);
        }
        if (keys_load_public(path, pub, err, sizeof err) != TS_EIO ||
            !strstr(err, root ? "who may not read it" : "whose file it is") ||
            !strstr(err, root ? "chmod 644' it" : "'chmod 644 ")) {
            fprintf(stderr, "public: %s\n", err);
            _exit(12);
        }
        if (keys_allow_load(allow, &al, err, sizeof err) != TS_EIO ||
            !strstr(err, root ? "'chown " : "'chmod 644 ")) {
            fprintf(stderr, "allow: %s\n", err);
            _exit(13);
        }
        if (keys_load_secret(hidden, &back, err, sizeof err) != TS_EIO ||
            !strstr(err, "who may not search a directory on the way to it") ||
            strstr(err, "chown")) {
            fprintf(stderr, "hidden: %s\n", err);
            _exit(14);
        }
        _exit(0);
    }
    int st = 0;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 0);
    assert_int_equal(chmod(path, 0600), 0);
    assert_int_equal(chmod(allow, 0600), 0);
    assert_int_equal(chmod(hid, 0700), 0);
    assert_int_equal(unlink(hidden), 0);
    assert_int_equal(rmdir(hid), 0);
}

static void parse_should_reject_mismatched_and_malformed_keys(void **state)
{
    char err[TS_ERRLEN], text[512];
    keys_pair a, b, kp;
    (void)state;

    assert_int_equal(keys_make_pair(&a, err, sizeof err), 0);
    assert_int_equal(keys_make_pair(&b, err, sizeof err), 0);
    snprintf(text, sizeof text, "public-key = %s\nsecret-key = %s\n", a.public_key, b.secret_key);
    assert_int_equal(keys_parse(text, strlen(text), &kp, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "does not belong"));
    /* a secret key alone: the public one is derived */
    snprintf(text, sizeof text, "# c\n\n  secret-key=%s  \r\n", a.secret_key);
    assert_int_equal(keys_parse(text, strlen(text), &kp, err, sizeof err), 0);
    assert_string_equal(kp.public_key, a.public_key);
    assert_int_equal(keys_parse("public-key = short\n", 19, &kp, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "line 1"));
    assert_int_equal(keys_parse("hello\n", 6, &kp, err, sizeof err), TS_EINVAL);
    assert_int_equal(keys_parse("", 0, &kp, err, sizeof err), TS_EINVAL);
    /* not NUL-terminated: the length is what counts */
    snprintf(text, sizeof text, "public-key = %sXYZ", a.public_key);
    assert_int_equal(keys_parse(text, strlen(text) - 3, &kp, err, sizeof err), 0);
    assert_int_equal(keys_parse(text, strlen(text), &kp, err, sizeof err), TS_EINVAL);
    /* "%%%%%" is 84*(85^4+...) > 2^32: not a valid Z85 group */
    assert_int_equal(keys_z85_valid("#####00000000000000000000000000000000000", 40), 0);
    assert_int_equal(keys_z85_valid(a.public_key, 40), 1);
    assert_int_equal(keys_z85_valid(a.public_key, 39), 0);
}

static void allow_list_should_hold_exactly_its_keys(void **state)
{
    char err[TS_ERRLEN], text[1024];
    unsigned char bin[32];
    keys_pair a, b, c;
    keys_allow *al = NULL;
    (void)state;

    assert_int_equal(keys_make_pair(&a, err, sizeof err), 0);
    assert_int_equal(keys_make_pair(&b, err, sizeof err), 0);
    assert_int_equal(keys_make_pair(&c, err, sizeof err), 0);
    snprintf(text, sizeof text, "# workers\npublic-key = %s\n%s worker-2 on host x\n\n", a.public_key,
             b.public_key);
    assert_int_equal(keys_allow_parse(text, strlen(text), &al, err, sizeof err), 0);
    assert_int_equal(keys_allow_count(al), 2);
    assert_non_null(zmq_z85_decode(bin, a.public_key));
    assert_true(keys_allow_has(al, bin));
    assert_non_null(zmq_z85_decode(bin, b.public_key));
    assert_true(keys_allow_has(al, bin));
    assert_non_null(zmq_z85_decode(bin, c.public_key));
    assert_false(keys_allow_has(al, bin));
    assert_false(keys_allow_has(NULL, bin));
    keys_allow_destroy(&al);
    assert_null(al);
    keys_allow_destroy(&al);
    assert_int_equal(keys_allow_parse("# none\n", 7, &al, err, sizeof err), 0);
    assert_int_equal(keys_allow_count(al), 0);
    keys_allow_destroy(&al);
    snprintf(text, sizeof text, "%s\nnot-a-key\n", a.public_key);
    assert_int_equal(keys_allow_parse(text, strlen(text), &al, err, sizeof err), TS_EINVAL);
    assert_null(al);
    assert_non_null(strstr(err, "line 2"));
}

static void allow_load_should_read_concatenated_pub_files(void **state)
{
    char err[TS_ERRLEN], p1[4096], p2[4096], list[512], cmd[12000];
    keys_pair a, b;
    keys_allow *al = NULL;
    unsigned char bin[32];
    (void)state;

    assert_int_equal(keys_make_pair(&a, err, sizeof err), 0);
    assert_int_equal(keys_make_pair(&b, err, sizeof err), 0);
    assert_int_equal(keys_write_pair(&a, s_dir, "ca", 0, NULL, p1, sizeof p1, err, sizeof err), 0);
    assert_int_equal(keys_write_pair(&b, s_dir, "cb", 0, NULL, p2, sizeof p2, err, sizeof err), 0);
    snprintf(list, sizeof list, "%s/clients.allow", s_dir);
    snprintf(cmd, sizeof cmd, "cat '%s' '%s' > '%s' && chmod 644 '%s'", p1, p2, list, list);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(keys_allow_load(list, &al, err, sizeof err), 0);
    assert_int_equal(keys_allow_count(al), 2);
    assert_non_null(zmq_z85_decode(bin, b.public_key));
    assert_true(keys_allow_has(al, bin));
    keys_allow_destroy(&al);
    s_write(list, "garbage\n", 0644);
    assert_int_equal(keys_allow_load(list, &al, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, list));
}

static void allow_load_should_refuse_a_list_group_or_others_can_write(void **state)
{
    char err[TS_ERRLEN], list[512];
    keys_pair a;
    keys_allow *al = NULL;
    (void)state;

    assert_int_equal(keys_make_pair(&a, err, sizeof err), 0);
    snprintf(list, sizeof list, "%s/w.allow", s_dir);
    char text[128];
    snprintf(text, sizeof text, "%s worker-1\n", a.public_key);
    s_write(list, text, 0664);
    assert_int_equal(keys_allow_load(list, &al, err, sizeof err), TS_EINVAL);
    assert_null(al);
    assert_non_null(strstr(err, "writable by its group"));
    assert_non_null(strstr(err, "chmod go-w"));
    s_write(list, text, 0646);
    assert_int_equal(keys_allow_load(list, &al, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "writable by others"));
    s_write(list, text, 0644);
    assert_int_equal(keys_allow_load(list, &al, err, sizeof err), 0);
    assert_int_equal(keys_allow_count(al), 1);
    assert_non_null(keys_allow_key(al, 0));
    assert_null(keys_allow_key(al, 1));
    keys_allow_destroy(&al);
}

static void client_files_should_need_both_or_neither(void **state)
{
    char err[TS_ERRLEN], kp_path[4096], pp_path[4096];
    keys_pair kp;
    void *ctx = zmq_ctx_new(), *d = zmq_socket(ctx, ZMQ_DEALER);
    (void)state;

    assert_int_equal(curve_setup_client_files(d, NULL, "", err, sizeof err), 0);
    assert_int_equal(keys_make_pair(&kp, err, sizeof err), 0);
    assert_int_equal(keys_write_pair(&kp, s_dir, "peer", 0, kp_path, pp_path, sizeof kp_path, err,
                                     sizeof err), 0);
    assert_int_equal(curve_setup_client_files(d, kp_path, NULL, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "broker's public key"));
    assert_int_equal(curve_setup_client_files(d, NULL, pp_path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "keygen"));
    assert_int_equal(curve_setup_client_files(d, kp_path, pp_path, err, sizeof err), 0);
    assert_int_equal(chmod(kp_path, 0604), 0);
    assert_int_equal(curve_setup_client_files(d, kp_path, pp_path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "chmod 600"));
    zmq_close(d);
    zmq_ctx_term(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(keygen_should_write_secret_0600_and_public_0644),
        cmocka_unit_test(keygen_should_leave_no_half_pair),
        cmocka_unit_test(secret_load_should_refuse_group_or_world_readable_files),
        cmocka_unit_test(load_should_name_the_user_who_may_not_read_the_file),
        cmocka_unit_test(parse_should_reject_mismatched_and_malformed_keys),
        cmocka_unit_test(allow_list_should_hold_exactly_its_keys),
        cmocka_unit_test(allow_load_should_read_concatenated_pub_files),
        cmocka_unit_test(allow_load_should_refuse_a_list_group_or_others_can_write),
        cmocka_unit_test(client_files_should_need_both_or_neither),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
