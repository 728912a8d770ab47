# Several models in one benchmark: lan2cb bench data/missions --models examples/models.yaml
# Table I shows one row group per model, in this order, and bench.md / index.html show them side
# by side. Keys are never written here: api_key_env is the NAME of the environment variable that
# holds the key (default: the provider's own, e.g. OPENAI_API_KEY for openai/).
models:
  - model: openai/gpt-4.1
    api_key_env: OPENAI_API_KEY
  - model: ollama/qwen2.5-coder:7b          # the preset's server: http://localhost:11434/v1, no key
  - model: qwen2.5-coder-32b                # any OpenAI-compatible server
    base_url: http://127.0.0.1:8000/v1
    api_key_env: LOCAL_SERVER_KEY
