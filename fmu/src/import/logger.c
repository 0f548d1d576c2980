/* The importer's FMI 2.0 logger (book: fmi.md#importing-fmus). An FMU logs printf-style with a
 * variable argument list, which stable Rust cannot receive; this function formats the message
 * and hands it, as one string, to the sink the importer stored at the start of the component
 * environment. A message longer than the buffer is cut. */
#include <stdarg.h>
#include <stdio.h>

typedef void (*percussim_fmi_sink)(void *data, int status, const char *category,
                                   const char *message);

/* The component environment the importer passes: its sink first, then the sink's data. */
struct percussim_fmi_environment {
    percussim_fmi_sink sink;
    void *data;
};

void percussim_fmi2_logger(void *env, const char *instance, int status, const char *category,
                           const char *format, ...) {
    (void)instance;
    struct percussim_fmi_environment *e = env;
    if (e == NULL || e->sink == NULL || format == NULL) return;
    char message[4096];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    e->sink(e->data, status, category ? category : "", message);
}
