# kubectl apply -k deploy/k8s: the mission of ecoflight.yaml on a real cluster. Point the image at a
# registry the nodes can pull from: edit newName/newTag below, or with the kustomize CLI
#   (cd deploy/k8s && kustomize edit set image localhost/ecoflight=registry.example.org/ecoflight:0.1.0)
# `kubectl kustomize deploy/k8s` renders it without a cluster.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ecoflight.yaml
images:
  - name: localhost/ecoflight
    newName: localhost/ecoflight
    newTag: latest
