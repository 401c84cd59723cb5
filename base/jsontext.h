/* jsontext.h - checks on the raw text of a JSON document that cJSON does
 * not make: cJSON keeps C strings, so a \u0000 escape in a string cuts
 * it there, and the rest of the string (or of a key) is lost without a
 * word. The study spec parser and the model manifest reader refuse such
 * text with the JSON path of the string.
 *
 * json_text_nul(text, len) lexes text (len bytes, already accepted by
 * cJSON) once, keeping the path of the string it is in ("name",
 * "factors[0].name", "groups[0].base.description"), and refuses a
 * \u0000 escape in any string or key, or a raw 0 byte anywhere:
 *   "factors[0].name holds \u0000 (a NUL character, byte 41), which
 *    tsimoa cannot keep; remove it"
 * An escaped backslash before u0000 ("\\u0000") is text, not a NUL.
 * TS_OK or TS_EINVAL with the message in err. */
#ifndef TS_JSONTEXT_H
#define TS_JSONTEXT_H

#include <stddef.h>

/* nesting deeper than cJSON's own limit is refused */
#define JSON_TEXT_MAX_DEPTH 1000

int json_text_nul(const char *text, size_t len, char *err, size_t errlen);

#endif
