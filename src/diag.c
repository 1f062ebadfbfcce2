/* src/diag.c — result code strings, from the one X-macro table in diag.h. */
#include "facespline/diag.h"

#define FSP_RESULT_TEXT_(name, text) text,
#define FSP_RESULT_NAME_(name, text) #name,
static const char *const result_text[] = { FSP_RESULTS(FSP_RESULT_TEXT_) };
static const char *const result_names[] = { FSP_RESULTS(FSP_RESULT_NAME_) };

const char *fsp_result_string(fsp_result result)
{
    if ((int)result < 0 || result >= FSP_RESULT_COUNT)
        return "unknown result";
    return result_text[result];
}

const char *fsp_result_name(fsp_result result)
{
    if ((int)result < 0 || result >= FSP_RESULT_COUNT)
        return "FSP_E_UNKNOWN";
    return result_names[result];
}
