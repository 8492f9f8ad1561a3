"""Reference twin of model/bpe_tokenizer: OpenAI CLIP's simple_tokenizer algorithm in plain Python.

Same documented deviations as the C++ (no ftfy / html.unescape). The pre-tokenisation regex uses the
`re` module (Debian's python3-regex is not installed) with \\p{L} / \\p{N} spelled out as explicit
character classes built from unicodedata, so it is exact Unicode here; the C++ is exact only on the
blocks listed in bpe_tokenizer.hpp, and the tests keep to those.
"""
import functools
import gzip
import heapq
import re
import sys
import unicodedata

import numpy as np

CONTEXT = 77
MAX_MERGES = 49152 - 256 - 2


def bytes_to_unicode():
    """GPT-2 / CLIP table: byte -> printable character (dict insertion order = vocabulary order)."""
    keep = list(range(ord("!"), ord("~") + 1)) + list(range(ord("¡"), ord("¬") + 1)) + list(range(ord("®"), ord("ÿ") + 1))
    chars = keep[:]
    extra = 0
    for b in range(256):
        if b not in keep:
            keep.append(b)
            chars.append(256 + extra)
            extra += 1
    return dict(zip(keep, map(chr, chars)))


def _category_class(prefix):
    """A regex character-class body matching every code point whose category starts with prefix."""
    parts, start = [], None
    for cp in range(sys.maxunicode + 2):
        hit = cp <= sys.maxunicode and unicodedata.category(chr(cp)).startswith(prefix)
        if hit and start is None:
            start = cp
        elif not hit and start is not None:
            parts.append(re.escape(chr(start)) + ("-" + re.escape(chr(cp - 1)) if cp - 1 > start else ""))
            start = None
    return "".join(parts)


@functools.lru_cache(maxsize=1)
def _pattern():
    letters, numbers = _category_class("L"), _category_class("N")
    return re.compile(
        r"<\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d"
        rf"|[{letters}]+|[{numbers}]|[^\s{letters}{numbers}]+",
        re.IGNORECASE)


def clean(text):
    return re.sub(r"\s+", " ", text).strip().lower()


class BpeTokenizer:
    def __init__(self, path):
        with open(path, "rb") as f:
            raw = f.read()
        if raw[:2] == b"\x1f\x8b":
            raw = gzip.decompress(raw)
        lines = raw.decode("utf-8").split("\n")
        while lines and not lines[-1].strip("\r"):
            lines.pop()
        if not lines or not lines[0].startswith("#"):
            raise ValueError(f"{path}: missing '#version' header")
        merges = [tuple(line.rstrip("\r").split()) for line in lines[1:MAX_MERGES + 1]]
        for i, m in enumerate(merges):
            if len(m) != 2:
                raise ValueError(f"{path}: line {i + 2}: expected two symbols")
        self.byte_encoder = bytes_to_unicode()
        vocab = list(self.byte_encoder.values())
        vocab += [v + "</w>" for v in vocab]
        vocab += ["".join(m) for m in merges]
        vocab += ["<|startoftext|>", "<|endoftext|>"]
        self.encoder = dict(zip(vocab, range(len(vocab))))
        self.ranks = dict(zip(merges, range(len(merges))))
        self.sot, self.eot = len(vocab) - 2, len(vocab) - 1
        self.vocab_size = len(vocab)
        self.cache = {"<|startoftext|>": ["<|startoftext|>"], "<|endoftext|>": ["<|endoftext|>"]}

    def bpe(self, token):
        if token in self.cache:
            return self.cache[token]
        word = list(token[:-1]) + [token[-1] + "</w>"]
        while len(word) > 1:
            pairs = set(zip(word, word[1:]))
            best = min(pairs, key=lambda p: self.ranks.get(p, float("inf")))
            if best not in self.ranks:
                break
            out, i = [], 0
            while i < len(word):
                if i < len(word) - 1 and (word[i], word[i + 1]) == best:
                    out.append(word[i] + word[i + 1])
                    i += 2
                else:
                    out.append(word[i])
                    i += 1
            word = out
        self.cache[token] = word
        return word

    def encode(self, text):
        ids = []
        for piece in _pattern().findall(clean(text)):
            symbols = "".join(self.byte_encoder[b] for b in piece.encode("utf-8"))
            ids.extend(self.encoder[s] for s in self.bpe(symbols))
        return ids

    def tokenize(self, texts, context=CONTEXT):
        out = np.zeros((len(texts), context), dtype=np.int64)
        for row, text in enumerate(texts):
            ids = [self.sot] + self.encode(text) + [self.eot]
            if len(ids) > context:
                ids = ids[:context]
                ids[-1] = self.eot
            out[row, :len(ids)] = ids
        return out


def _merge_word(word, pair):
    out, i = [], 0
    while i < len(word):
        if i < len(word) - 1 and (word[i], word[i + 1]) == pair:
            out.append(word[i] + word[i + 1])
            i += 2
        else:
            out.append(word[i])
            i += 1
    return tuple(out)


def train_merges(corpus, n_merges):
    """A tiny byte-level BPE trainer (for test merges files): the most frequent adjacent pair first,
    ties broken by the pair itself, over the pieces of `corpus` as the tokenizer splits them. Pair
    counts are updated incrementally, only for the words that contain the merged pair."""
    enc = bytes_to_unicode()
    words = {}
    for text in corpus:
        for piece in _pattern().findall(clean(text)):
            symbols = [enc[b] for b in piece.encode("utf-8")]
            symbols[-1] += "</w>"
            words[tuple(symbols)] = words.get(tuple(symbols), 0) + 1
    pair_count, pair_words, heap = {}, {}, []  # heap: lazily updated (-count, pair) entries

    def account(word, count, sign):
        for p in zip(word, word[1:]):
            pair_count[p] = pair_count.get(p, 0) + sign * count
            heapq.heappush(heap, (-pair_count[p], p))
            if sign > 0:
                pair_words.setdefault(p, set()).add(word)
    for w, c in words.items():
        account(w, c, +1)
    merges = []
    while len(merges) < n_merges and heap:
        neg, best = heapq.heappop(heap)
        if -neg != pair_count.get(best, 0) or neg >= 0:
            continue  # stale entry
        merges.append(best)
        for w in list(pair_words.pop(best, ())):
            if w not in words:
                continue
            c = words.pop(w)
            account(w, c, -1)
            merged = _merge_word(w, best)
            words[merged] = words.get(merged, 0) + c
            account(merged, c, +1)
        pair_count.pop(best, None)
    return merges
