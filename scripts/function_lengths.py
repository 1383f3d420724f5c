#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Lengths of the function bodies in C++ and GLSL files, from the first line of the signature to the
closing brace. A brace-matching scan, not a parser: a block opened right after a parenthesised
signature at namespace or class scope is a function (lambdas and nested blocks count in their
enclosing function). Usage: function_lengths.py [--max N] FILE...; with --max it prints the functions
longer than N lines and exits 1 if there are any, else it prints every function, longest first."""
import re
import sys

CONTROL = re.compile(r'^(if|for|while|switch|catch|do|else|return|case)\b')


def strip(text):
    """The text with comments, string and character literals blanked (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(')' + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c in '"\'':
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            out.append(' ' * (min(j + 1, n) - i))
            i = j + 1
        elif c == '#' and (i == 0 or text[i - 1] == '\n'):
            j = text.find('\n', i)  # preprocessor line
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def functions(path):
    text = strip(open(path, encoding='utf-8', errors='replace').read())
    stack = []  # (kind, start line, name)
    stmt_start = 0
    results = []
    line = 1
    for i, c in enumerate(text):
        if c == '\n':
            line += 1
        elif c in ';':
            stmt_start = i + 1
        elif c == '{':
            head = text[stmt_start:i].strip()
            enclosing_is_scope = all(k != 'function' for k, _, _ in stack)
            kind = 'block'
            name = ''
            if enclosing_is_scope:
                flat = ' '.join(head.split())
                if re.match(r'^(namespace|extern)\b', flat) or flat == '':
                    kind = 'scope'
                elif re.match(r'^(template\s*<.*>\s*)?(class|struct|union|enum)\b', flat) and \
                        '(' not in flat.split(':')[0]:
                    kind = 'scope'
                elif '(' in flat and not CONTROL.match(flat) and '=' not in flat.split('(')[0]:
                    kind = 'function'
                    m = re.search(r'([~\w:]+)\s*\(', flat)
                    name = m.group(1) if m else flat[:40]
                else:
                    kind = 'scope' if not stack else stack[-1][0]
            start = line - head.count('\n')
            stack.append((kind, start, name))
            stmt_start = i + 1
        elif c == '}':
            if stack:
                kind, start, name = stack.pop()
                if kind == 'function':
                    results.append((line - start + 1, start, name))
            stmt_start = i + 1
    return results


def main(argv):
    limit = None
    if len(argv) > 1 and argv[1] == '--max':
        limit = int(argv[2])
        argv = argv[2:]
    rows = []
    for path in argv[1:]:
        rows += [(n, path, start, name) for n, start, name in functions(path)]
    rows.sort(reverse=True)
    if limit is None:
        for n, path, start, name in rows:
            print(f'{n:5d} {path}:{start} {name}')
        return 0
    long = [r for r in rows if r[0] > limit]
    for n, path, start, name in long:
        print(f'{path}:{start}: {name} is {n} lines, over {limit}')
    return 1 if long else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
