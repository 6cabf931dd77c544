#!/usr/bin/env python3
"""Checks how the folders of include/lithodem depend on each other.

Usage: check_folders.py INCLUDE_DIR      (the directory that holds lithodem/)

Reads the `#include <lithodem/...>` lines of every header and fails, naming the headers, when
  * a folder includes a folder that (transitively) includes it: a cycle;
  * a header of core/ includes contact/, detect/, integrate/, boundary/ or scene/, or reaches
    a law's kernel (a *_simd header) through its includes;
  * a header of core/ or scene/ (the engine) reaches a *_simd header, or its code (comments
    and strings aside) names a law (basic_linear_law, linear_law, contact::linear,
    parallel_bond, anything with "jiang").
Headers that carry the line `// lithodem: forwarding header` only keep old include paths
working: their includes are not dependencies of their folder, and they must hold nothing but
includes.
"""

import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s*<lithodem/([^>]+)>', re.M)
FORWARDING = '// lithodem: forwarding header'
LAW_NAMES = re.compile(r'\b(basic_linear_law|linear_law|parallel_bond\w*|\w*jiang\w*|'
                       r'contact::linear(_rolling)?)\b', re.I)
BELOW_CORE_FORBIDDEN = ('contact', 'detect', 'integrate', 'boundary', 'scene')


def folder_of(rel):
    return rel.split('/')[0] if '/' in rel else ''


def strip_comments_and_strings(text):
    text = re.sub(r'/\*.*?\*/', ' ', text, flags=re.S)
    text = re.sub(r'//[^\n]*', ' ', text)
    return re.sub(r'"(\\.|[^"\\\n])*"', '""', text)


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = os.path.join(sys.argv[1], 'lithodem')
    headers = {}
    for base, _, files in os.walk(root):
        for f in files:
            if f.endswith('.hpp'):
                path = os.path.join(base, f)
                rel = os.path.relpath(path, root).replace(os.sep, '/')
                with open(path, encoding='utf-8') as fh:
                    headers[rel] = fh.read()
    includes = {h: INCLUDE.findall(t) for h, t in headers.items()}
    forwarding = {h for h, t in headers.items() if FORWARDING in t}
    errors = []

    for h in sorted(forwarding):
        code = strip_comments_and_strings(headers[h])
        rest = [l for l in code.splitlines()
                if l.strip() and not re.match(r'\s*#\s*(include|ifndef|define|endif)', l)]
        if rest:
            errors.append(f'{h}: a forwarding header holds more than includes: {rest[0].strip()}')

    # Folder graph, with one witness header pair per edge.
    edges = {}
    for h, incs in includes.items():
        if h in forwarding:
            continue
        a = folder_of(h)
        for inc in incs:
            if inc not in headers:
                errors.append(f'{h}: includes <lithodem/{inc}>, which does not exist')
                continue
            b = folder_of(inc)
            if a and b and a != b:
                edges.setdefault(a, {}).setdefault(b, (h, inc))

    def path(src, dst):
        # A folder path src -> ... -> dst, or None.
        stack, seen = [[src]], {src}
        while stack:
            p = stack.pop()
            for n in sorted(edges.get(p[-1], {})):
                if n == dst:
                    return p + [n]
                if n not in seen:
                    seen.add(n)
                    stack.append(p + [n])
        return None

    reported = set()
    for a in sorted(edges):
        for b in sorted(edges[a]):
            back = path(b, a)
            if back and frozenset((a, b)) not in reported:
                reported.add(frozenset((a, b)))
                h, inc = edges[a][b]
                bh, binc = edges[back[0]][back[1]]
                errors.append(f'folder cycle {" -> ".join([a] + back)}: {h} includes {inc}, '
                              f'and {bh} includes {binc}')

    def reach(h):
        out, todo = set(), [h]
        while todo:
            for inc in includes.get(todo.pop(), []):
                if inc not in out:
                    out.add(inc)
                    todo.append(inc)
        return out

    for h in sorted(headers):
        if h in forwarding:
            continue
        f = folder_of(h)
        if f == 'core':
            for inc in includes[h]:
                if folder_of(inc) in BELOW_CORE_FORBIDDEN:
                    errors.append(f'{h}: core/ includes {inc} (core/ sits below every policy)')
        if f in ('core', 'scene'):
            for inc in sorted(reach(h)):
                if inc.endswith('_simd.hpp'):
                    errors.append(f'{h}: the engine reaches the law kernel {inc} '
                                  '(a law brings its kernel: contact/kernel.hpp)')
            m = LAW_NAMES.search(strip_comments_and_strings(headers[h]))
            if m:
                errors.append(f'{h}: the engine names a law ({m.group(0)})')

    for e in errors:
        print('layout: ' + e)
    if not errors:
        order = sorted(edges.items())
        print(f'layout: {len(headers)} headers, no folder cycle; folder dependencies:')
        for a, bs in order:
            print(f'  {a} -> {", ".join(sorted(bs))}')
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
