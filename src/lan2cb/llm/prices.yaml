# LLM prices in USD per million tokens (OpenAI standard-tier list prices).
# input: prompt tokens; cached_input: prompt tokens served from the prompt cache; output: completion.
# Keys are bare model names (dated snapshots such as gpt-4.1-2025-04-14 use their base name) or
# full labels ("azure/my-deployment"). Models of the free providers cost 0; any other model that is
# not listed costs "unknown" (null), never 0.
# Override or extend with your own file of the same shape: LAN2CB_PRICES=/path/to/prices.yaml
free_providers: [ollama, vllm, lmstudio, llamacpp, scripted]
models:
  gpt-4.1: {input: 2.00, cached_input: 0.50, output: 8.00}
  manual: {input: 0.0, cached_input: 0.0, output: 0.0}   # answered by a person or a chat UI
  gpt-4.1-mini: {input: 0.40, cached_input: 0.10, output: 1.60}
  gpt-4.1-nano: {input: 0.10, cached_input: 0.025, output: 0.40}
  gpt-4o: {input: 2.50, cached_input: 1.25, output: 10.00}
  gpt-4o-mini: {input: 0.15, cached_input: 0.075, output: 0.60}
  o4-mini: {input: 1.10, cached_input: 0.275, output: 4.40}
  o3: {input: 2.00, cached_input: 0.50, output: 8.00}
