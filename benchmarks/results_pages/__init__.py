"""The renderers of docs/results.md and the README's headline table, one module per part."""
