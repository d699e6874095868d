#include "svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* text with the XML specials escaped */
static void put_escaped(FILE *fp, const char *t, size_t n)
{
    for (size_t i = 0; i < n && t[i] != '\0'; i++) {
        switch (t[i]) {
        case '<': fputs("&lt;", fp); break;
        case '>': fputs("&gt;", fp); break;
        case '&': fputs("&amp;", fp); break;
        case '"': fputs("&quot;", fp); break;
        default: fputc(t[i], fp); break;
        }
    }
}

/* the lines of `text` wrapped at spaces to at most max_chars each; writes them (when fp is not
 * NULL) from baseline y on, line_h apart; returns the number of lines */
static int wrapped_text(FILE *fp, double x, double y, const char *text, size_t max_chars, double line_h,
                        const char *attrs)
{
    int lines = 0;
    const char *p = text;
    while (*p != '\0') {
        while (*p == ' ') p++;
        if (*p == '\0') break;
        size_t len = strlen(p);
        size_t cut = len;
        if (len > max_chars) {
            cut = max_chars;
            while (cut > 0 && p[cut] != ' ') cut--;
            if (cut == 0) cut = max_chars; /* one long word: cut it */
        }
        if (fp != NULL) {
            fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" %s>", x, y + line_h * lines, attrs);
            put_escaped(fp, p, cut);
            fputs("</text>\n", fp);
        }
        lines++;
        p += cut;
    }
    return lines;
}

/* a grid step of 1, 2 or 5 x 10^k giving about 6 to 12 lines over span */
static double grid_step(double span)
{
    const double raw = span / 8.0;
    const double mag = pow(10.0, floor(log10(raw)));
    const double f = raw / mag;
    return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

int svg_plot(const char *file, const char *title, const svg_layer_t *layers, size_t n_layers)
{
    return svg_plot_axes(file, title, "x [m]", "y [m]", layers, n_layers);
}

int svg_plot_axes(const char *file, const char *title, const char *xlabel, const char *ylabel, const svg_layer_t *layers,
                  size_t n_layers)
{
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t l = 0; l < n_layers; l++) {
        for (size_t i = 0; i < layers[l].n; i++) {
            const double x = layers[l].xy[i * layers[l].stride];
            const double y = layers[l].xy[i * layers[l].stride + 1];
            if (!isfinite(x) || !isfinite(y)) continue;
            x0 = fmin(x0, x);
            x1 = fmax(x1, x);
            y0 = fmin(y0, y);
            y1 = fmax(y1, y);
        }
    }
    if (!(x1 >= x0)) {
        x0 = y0 = -1;
        x1 = y1 = 1;
    }
    const double pad = 0.05 * fmax(x1 - x0, y1 - y0) + 1.0;
    x0 -= pad;
    x1 += pad;
    y0 -= pad;
    y1 += pad;
    const double W = 900.0;
    const double sc = W / fmax(x1 - x0, y1 - y0);
    const double w = (x1 - x0) * sc;
    const double h = (y1 - y0) * sc;
    FILE *fp = fopen(file, "w");
    if (fp == NULL) {
        fprintf(stderr, "lslam: cannot write %s: %s\n", file, strerror(errno));
        return -1;
    }
    const double left = 70.0; /* room for the y numbers */
    const double width = left + w + 20.0;
    const size_t title_chars = (size_t)((width - 20.0) / 9.0); /* 16 px sans-serif: about 9 px a character */
    const int title_lines = wrapped_text(NULL, 0, 0, title, title_chars, 20.0, "");
    const double top = 20.0 + 20.0 * title_lines;
    const double legend = 22.0 * (double)n_layers + 10.0;
    const double bottom = 40.0; /* room for the x numbers and the axis name */
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"14\">\n", width, h + top + bottom + legend + 10);
    fprintf(fp, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    wrapped_text(fp, 10, 24, title, title_chars, 20.0, "font-size=\"16\"");
    /* grid with the coordinates in metres */
    const double step = grid_step(fmax(x1 - x0, y1 - y0));
    fprintf(fp, "<g stroke=\"#e4e4e4\" stroke-width=\"1\">\n");
    for (double gx = ceil(x0 / step) * step; gx <= x1; gx += step) {
        const double px = left + (gx - x0) * sc;
        fprintf(fp, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", px, top, px, top + h);
    }
    for (double gy = ceil(y0 / step) * step; gy <= y1; gy += step) {
        const double py = top + (y1 - gy) * sc;
        fprintf(fp, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", left, py, left + w, py);
    }
    fprintf(fp, "</g>\n<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                "stroke=\"#888\"/>\n", left, top, w, h);
    fprintf(fp, "<g fill=\"#555\" font-size=\"12\">\n");
    for (double gx = ceil(x0 / step) * step; gx <= x1; gx += step) {
        fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n", left + (gx - x0) * sc,
                top + h + 16, fabs(gx) < 1e-9 * step ? 0.0 : gx);
    }
    for (double gy = ceil(y0 / step) * step; gy <= y1; gy += step) {
        fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n", left - 6,
                top + (y1 - gy) * sc + 4, fabs(gy) < 1e-9 * step ? 0.0 : gy);
    }
    fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n", left + w / 2, top + h + 32, xlabel);
    fprintf(fp, "<text x=\"14\" y=\"%.1f\" text-anchor=\"middle\" transform=\"rotate(-90 14 %.1f)\">%s</text>\n",
            top + h / 2, top + h / 2, ylabel);
    fprintf(fp, "</g>\n");
    for (size_t l = 0; l < n_layers; l++) {
        const svg_layer_t *L = &layers[l];
        if (L->style == SVG_LINE || L->style == SVG_DASH) {
            /* a point that is not finite breaks the line (a gap in the path: nothing is drawn across it) */
            int open = 0;
            for (size_t i = 0; i < L->n; i++) {
                const double x = L->xy[i * L->stride];
                const double y = L->xy[i * L->stride + 1];
                if (!(isfinite(x) && isfinite(y))) {
                    if (open) fprintf(fp, "\"/>\n");
                    open = 0;
                    continue;
                }
                if (!open) {
                    fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\"%s points=\"", L->color,
                            L->style == SVG_DASH ? " stroke-dasharray=\"5,4\"" : "");
                    open = 1;
                }
                fprintf(fp, "%.1f,%.1f ", left + (x - x0) * sc, top + (y1 - y) * sc);
            }
            if (open) fprintf(fp, "\"/>\n");
        } else {
            for (size_t i = 0; i < L->n; i++) {
                const double px = left + (L->xy[i * L->stride] - x0) * sc;
                const double py = top + (y1 - L->xy[i * L->stride + 1]) * sc;
                if (!isfinite(px) || !isfinite(py)) continue;
                if (L->style == SVG_DOTS) {
                    fprintf(fp, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"none\" stroke=\"%s\"/>\n", px, py,
                            L->color);
                } else {
                    fprintf(fp, "<path d=\"M%.1f %.1fl6 6m0 -6l-6 6\" stroke=\"%s\" stroke-width=\"1.5\"/>\n",
                            px - 3, py - 3, L->color);
                }
            }
        }
        /* the legend's swatch is drawn as the series is: a line, a dashed line, a circle, a cross */
        const double ly = top + h + bottom + 22.0 * (double)(l + 1) - 8.0;
        if (L->style == SVG_LINE || L->style == SVG_DASH) {
            fprintf(fp, "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"%s\" stroke-width=\"2\"%s/>",
                    left, ly - 4, left + 18, ly - 4, L->color, L->style == SVG_DASH ? " stroke-dasharray=\"5,4\"" : "");
        } else if (L->style == SVG_DOTS) {
            fprintf(fp, "<circle cx=\"%.0f\" cy=\"%.0f\" r=\"3\" fill=\"none\" stroke=\"%s\"/>", left + 9, ly - 4,
                    L->color);
        } else {
            fprintf(fp, "<path d=\"M%.0f %.0fl6 6m0 -6l-6 6\" stroke=\"%s\" stroke-width=\"1.5\"/>", left + 6, ly - 7,
                    L->color);
        }
        wrapped_text(fp, left + 26, ly, L->label, 200, 18.0, "");
    }
    fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" fill=\"#888\" text-anchor=\"end\">grid %g m</text>\n", left + w,
            top + h + bottom + 14, step);
    fprintf(fp, "</svg>\n");
    const int bad = ferror(fp);
    fclose(fp);
    return bad ? -1 : 0;
}

int svg_heatmap(const char *file, const char *title, const char *const *rows, size_t n_rows,
                const char *const *cols, size_t n_cols, const double *values, const double *lo, const double *hi,
                const char *note)
{
    FILE *fp = fopen(file, "w");
    if (fp == NULL) {
        fprintf(stderr, "lslam: cannot write %s: %s\n", file, strerror(errno));
        return -1;
    }
    const double cw = 130.0;
    const double ch = 44.0;
    const double lx = 150.0;
    const double width = lx + cw * (double)n_cols + 20;
    const size_t title_chars = (size_t)((width - 20.0) / 9.0);
    const size_t note_chars = (size_t)((width - 20.0) / 7.5);
    const int title_lines = wrapped_text(NULL, 0, 0, title, title_chars, 20.0, "");
    const int note_lines = note != NULL ? wrapped_text(NULL, 0, 0, note, note_chars, 18.0, "") : 0;
    const double ty = 50.0 + 20.0 * title_lines;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"14\">\n", width,
            ty + ch * (double)n_rows + 30 + 18.0 * note_lines);
    fprintf(fp, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    wrapped_text(fp, 10, 24, title, title_chars, 20.0, "font-size=\"16\"");
    for (size_t c = 0; c < n_cols; c++) {
        fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">", lx + cw * ((double)c + 0.5), ty - 10);
        put_escaped(fp, cols[c], strlen(cols[c]));
        fputs("</text>\n", fp);
    }
    for (size_t r = 0; r < n_rows; r++) {
        fprintf(fp, "<text x=\"10\" y=\"%.0f\">", ty + ch * ((double)r + 0.6));
        put_escaped(fp, rows[r], strlen(rows[r]));
        fputs("</text>\n", fp);
        for (size_t c = 0; c < n_cols; c++) {
            const double v = values[r * n_cols + c];
            /* a cell whose interval holds 1 (or is not finite) has not shown a side: drawn grey with
             * its interval, not coloured as a result */
            const double a = lo != NULL ? lo[r * n_cols + c] : v, z = hi != NULL ? hi[r * n_cols + c] : v;
            const int resolved = isfinite(a) && isfinite(z) && (z < 1.0 || a > 1.0);
            if (!resolved) {
                fprintf(fp, "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"#e8e8e8\" "
                            "stroke=\"#999\"/>\n", lx + cw * (double)c, ty + ch * (double)r, cw, ch);
                fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\" font-size=\"11\" fill=\"#555\">%.2f "
                            "[%.3g, %.3g]</text>\n", lx + cw * ((double)c + 0.5), ty + ch * ((double)r + 0.62), v, a, z);
                continue;
            }
            /* log scale: 0.5 -> green, 1 -> white, 2 -> red */
            double t = isfinite(v) && v > 0 ? log2(v) : 0.0;
            if (t > 1) t = 1;
            if (t < -1) t = -1;
            const int R = t > 0 ? 255 : (int)(255 * (1 + t));
            const int G = t < 0 ? 255 : (int)(255 * (1 - t));
            const int B = (int)(255 * (1 - fabs(t)));
            fprintf(fp, "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"rgb(%d,%d,%d)\" "
                        "stroke=\"#999\"/>\n", lx + cw * (double)c, ty + ch * (double)r, cw, ch, R, G, B);
            fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">%.2f</text>\n",
                    lx + cw * ((double)c + 0.5), ty + ch * ((double)r + 0.62), v);
        }
    }
    if (note != NULL) {
        wrapped_text(fp, 10, ty + ch * (double)n_rows + 30, note, note_chars, 18.0, "fill=\"#555\"");
    }
    fprintf(fp, "</svg>\n");
    const int bad = ferror(fp);
    fclose(fp);
    return bad ? -1 : 0;
}
