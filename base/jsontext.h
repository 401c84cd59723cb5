/* jsontext.h - checks on the raw text of a JSON document that cJSON does
 * not make: cJSON keeps C strings, so a \u0000 escape in a string cuts
 * it there, and the rest of the string (or of a key) is lost without a
 * word; and it takes bytes that are not UTF-8. The study spec parser and
 * the model manifest reader refuse such text with the JSON path of the
 * string.
 *
 * json_text_check(text, len) lexes text (len bytes, already accepted by
 * cJSON) once, keeping the path of the string it is in ("name",
 * "factors[0].name", "groups[0].base.description"), and refuses
 *  - a \u0000 escape in any string or key, or a raw 0 byte anywhere:
 *      "factors[0].name holds \u0000 (a NUL character, byte 41), which
 *       tsimoa cannot keep; remove it"
 *    (an escaped backslash before u0000, "\\u0000", is text, not a NUL);
 *  - a string or key that is not UTF-8 (RFC 8259 asks for UTF-8, and
 *    cJSON passes any byte through, so a file saved as Latin-1 would go
 *    into every JSON answer that quotes it, which is then not valid JSON):
 *      "description is not UTF-8 text (byte 0xe9 at byte 57): save the
 *       file as UTF-8"
 * TS_OK or TS_EINVAL with the message in err. */
#ifndef TS_JSONTEXT_H
#define TS_JSONTEXT_H

#include <stddef.h>

/* nesting deeper than cJSON's own limit is refused */
#define JSON_TEXT_MAX_DEPTH 1000

int json_text_check(const char *text, size_t len, char *err, size_t errlen);

#endif
